// vgm-groundd's configuration file (strict JSON reader).
#include "fuzz_input.h"
#include "vgm/server/config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  (void)vgm::ReadGroundConfig(vgm::fuzz::AsFile(data, size, "_ground.json"));
  return 0;
}
