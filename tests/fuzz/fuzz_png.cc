// A downlinked image's bytes: decoded (8- and 16-bit grey, sBIT), as the ground does.
#include "fuzz_input.h"
#include "vgm/imaging/image.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  (void)vgm::DecodePng(vgm::fuzz::Text(data, size), "fuzz.png");
  return 0;
}
