// A samples CSV from outside (a data set's train/test file), for the testbed's arm.
#include "fuzz_input.h"
#include "vgm/io/dataset.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const vgm::NominalSystem system =
      vgm::ReadNominalSystem(std::string(VGM_SOURCE_DIR) + "/data/testbed").value();
  (void)vgm::ParseSamples(vgm::fuzz::Text(data, size), "samples.csv", system);
  return 0;
}
