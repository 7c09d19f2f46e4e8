#include "vgm/arm/dh_template.h"

namespace vgm {

std::vector<double> ArmToParams(const ArmModel& arm) {
  std::vector<double> p;
  p.reserve(static_cast<size_t>(NumArmParams(arm.NumJoints())));
  for (int k = 0; k < 3; ++k) p.push_back(arm.base_xyz[k]);
  for (int k = 0; k < 3; ++k) p.push_back(arm.base_rpy[k]);
  for (const DhJoint& j : arm.joints) p.insert(p.end(), {j.a, j.alpha, j.d, j.theta_offset});
  for (int k = 0; k < 3; ++k) p.push_back(arm.p_LastTool[k]);
  return p;
}

ArmModel ArmFromParams(const ArmModel& like, const double* p) {
  ArmModel arm = like;
  arm.base_xyz = {p[0], p[1], p[2]};
  arm.base_rpy = {p[3], p[4], p[5]};
  for (int i = 0; i < arm.NumJoints(); ++i) {
    const double* link = p + kArmBaseParams + kArmParamsPerJoint * i;
    arm.joints[i].a = link[0];
    arm.joints[i].alpha = link[1];
    arm.joints[i].d = link[2];
    arm.joints[i].theta_offset = link[3];
  }
  const double* tool = p + kArmBaseParams + kArmParamsPerJoint * arm.NumJoints();
  arm.p_LastTool = {tool[0], tool[1], tool[2]};
  return arm;
}

}  // namespace vgm
