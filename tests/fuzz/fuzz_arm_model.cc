// An arm.json from outside: parsed, and when it parses, its forward kinematics at zero.
#include "fuzz_input.h"
#include "vgm/arm/dh_chain.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto arm = vgm::ParseArmModel(vgm::fuzz::Text(data, size), "arm.json");
  if (!arm.ok()) return 0;
  const vgm::DhChain chain(*arm);
  (void)chain.ToolPosition(Eigen::VectorXd::Zero(chain.NumJoints()));
  return 0;
}
