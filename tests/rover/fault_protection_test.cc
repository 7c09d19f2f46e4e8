#include "vgm/rover/fault_protection.h"

#include <gtest/gtest.h>

namespace vgm {
namespace {

// A planar two-link arm in the rover's x-z plane (z down): unit links, joints about y.
ArmModel PlanarArm() {
  ArmModel arm;
  arm.name = "planar";
  // Rx(-pi/2) turns the DH z axis (the joint axis) onto the rover's y axis.
  arm.base_rpy = Eigen::Vector3d(-M_PI / 2, 0, 0);
  for (int i = 0; i < 4; ++i) {
    DhJoint j;
    j.name = "j" + std::to_string(i + 1);
    j.a = i < 2 ? 0.5 : 0.0;
    j.min = -3;
    j.max = 3;
    arm.joints.push_back(j);
  }
  return arm;
}

FaultProtectionOptions Options() {
  FaultProtectionOptions options;
  options.max_joint_step_rad = 2.0;
  options.link_radius_m = 0.0;
  return options;
}

TEST(FaultProtectionCheckPath, AcceptsAClearPath) {
  const FaultProtection protection(DhChain(PlanarArm()), Options());
  const Eigen::VectorXd start = Eigen::VectorXd::Zero(4);
  Eigen::VectorXd end = start;
  end[1] = 0.5;
  EXPECT_TRUE(protection.CheckPath(start, {end}).ok());
}

TEST(FaultProtectionCheckPath, RefusesJointLimitsAndLargeSteps) {
  const FaultProtection protection(DhChain(PlanarArm()), Options());
  const Eigen::VectorXd start = Eigen::VectorXd::Zero(4);
  Eigen::VectorXd beyond = start;
  beyond[0] = 3.1;
  const Status limit = protection.CheckPath(start, {beyond});
  EXPECT_NE(limit.message().find("pose 0: joint 1 (j1)"), std::string::npos) << limit.message();
  Eigen::VectorXd far = start;
  far[2] = 2.5;
  const Status step = protection.CheckPath(start, {far});
  EXPECT_NE(step.message().find("joint 3 (j3) steps 2.5 rad"), std::string::npos) << step.message();
  Eigen::VectorXd wrong(3);
  wrong.setZero();
  EXPECT_FALSE(protection.CheckPath(start, {wrong}).ok());
}

TEST(FaultProtectionCheckPath, FindsAKeepOutBetweenClearEnds) {
  // The tip sweeps a circle of radius 1 m about the base; a box on that circle, halfway
  // between two clear poses, is found only by checking the path.
  FaultProtectionOptions options = Options();
  const DhChain chain(PlanarArm());
  Eigen::VectorXd a = Eigen::VectorXd::Zero(4), b = a, mid = a;
  a[0] = -0.6;
  b[0] = 0.6;
  const Eigen::Vector3d p_mid = chain.ToolPosition(mid);
  options.keep_out.push_back(
      {"rock", p_mid - Eigen::Vector3d::Constant(0.02), p_mid + Eigen::Vector3d::Constant(0.02)});
  const FaultProtection protection(chain, options);
  EXPECT_TRUE(protection.CheckPath(a, {a}).ok());
  EXPECT_TRUE(protection.CheckPath(b, {b}).ok());
  const Status path = protection.CheckPath(a, {b});
  EXPECT_NE(path.message().find("keep-out volume 'rock'"), std::string::npos) << path.message();
  EXPECT_NE(path.message().find("on the way"), std::string::npos) << path.message();
}

TEST(FaultProtectionCheckPath, GroundPlaneCountsTheLinkRadius) {
  FaultProtectionOptions options = Options();
  const DhChain chain(PlanarArm());
  Eigen::VectorXd down = Eigen::VectorXd::Zero(4);
  down[0] = 1.0;
  double lowest = -1e9;  // the largest z (z is down) of the checked arm
  const std::vector<Eigen::Vector3d> points = chain.SkeletonPoints(down);
  for (size_t k = 1; k < points.size(); ++k) lowest = std::max(lowest, points[k].z());
  options.has_ground = true;
  options.ground_z_Rover = lowest + 0.05;
  EXPECT_TRUE(FaultProtection(chain, options).CheckPath(down, {down}).ok());
  options.link_radius_m = 0.06;
  const Status touching = FaultProtection(chain, options).CheckPath(down, {down});
  EXPECT_NE(touching.message().find("ground plane"), std::string::npos) << touching.message();
}

}  // namespace
}  // namespace vgm
