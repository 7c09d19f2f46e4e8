// vgm-roverd's configuration file (strict JSON reader).
#include "fuzz_input.h"
#include "vgm/rover/config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  (void)vgm::ReadRoverConfig(vgm::fuzz::AsFile(data, size, "_rover.json"));
  return 0;
}
