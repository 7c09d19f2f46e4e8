#include "vgm/imaging/fiducial.h"

#include <gtest/gtest.h>

#include "test_models.h"
#include "vgm/io/text.h"
#include "vgm/io/grid.h"

namespace vgm {
namespace {

TEST(PlateInLastLink, FollowsInterfacesSection6) {
  const ArmModel arm = ReadArmModel(testing::SourcePath("data/testbed/arm.json")).value();
  const Eigen::Isometry3d X = PlateInLastLink(arm);
  // No tool.normal: n points from the last link origin to the tool point.
  EXPECT_LT((X.linear().col(2) - arm.p_LastTool.normalized()).norm(), 1e-12);
  // x is the last link's y made orthogonal to n; the frame is right-handed and orthonormal.
  EXPECT_NEAR(X.linear().col(0).dot(arm.p_LastTool), 0, 1e-12);
  EXPECT_GT(X.linear().col(0).y(), 0.99);
  EXPECT_LT((X.linear().transpose() * X.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(X.linear().determinant(), 1, 1e-12);
  EXPECT_EQ(X.translation(), arm.p_LastTool);
}

TEST(PlateInLastLink, UsesTheGivenNormal) {
  ArmModel arm = ReadArmModel(testing::SourcePath("data/testbed/arm.json")).value();
  arm.tool_normal = Eigen::Vector3d(0, 0, -1);
  const Eigen::Isometry3d X = PlateInLastLink(arm);
  EXPECT_LT((X.linear().col(2) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);
  EXPECT_LT((X.linear().col(0) - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12);
}

TEST(PlateRegion, IsBlackWhereBothCoordinatesShareASign) {
  EXPECT_EQ(PlateRegionAt(0.01, 0.01), PlateRegion::kBlack);
  EXPECT_EQ(PlateRegionAt(-0.01, -0.01), PlateRegion::kBlack);
  EXPECT_EQ(PlateRegionAt(0.01, -0.01), PlateRegion::kWhite);
  EXPECT_EQ(PlateRegionAt(-0.01, 0.01), PlateRegion::kWhite);
  EXPECT_EQ(PlateRegionAt(0.021, 0.0), PlateRegion::kOff);
  EXPECT_EQ(PlateRegionAt(0.0, -0.0201), PlateRegion::kOff);
}

TEST(ArmModelReader, RefusesAToolAtTheLastOriginWithoutANormal) {
  std::string text = *ReadFile(testing::SourcePath("data/testbed/arm.json"));
  const auto at = text.find("-0.022588");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 9, "0.0");
  const auto zero = text.find("-0.128124");
  text.replace(zero, 9, "0.0");
  const auto arm = ParseArmModel(text, "arm.json");
  ASSERT_FALSE(arm.ok());
  EXPECT_NE(arm.status().message().find("tool.normal"), std::string::npos);
}

TEST(SolvePresenting, ReachesThePositionAndTurnsThePlateToTheCameras) {
  const ArmModel arm = ReadArmModel(testing::SourcePath("data/testbed/arm.json")).value();
  const DhChain chain(arm);
  const Eigen::Vector3d cameras = 0.5 * (testing::TestbedLeft().c + testing::TestbedRight().c);
  const auto grid = ReadGrid(testing::SourcePath("data/testbed/grid.json")).value();
  for (size_t i = 0; i < grid.size(); i += 7) {
    const auto q = SolvePresenting(chain, grid[i], cameras, chain.MidRange());
    ASSERT_TRUE(q.ok()) << q.status().message();
    EXPECT_LT((chain.ToolPosition(q.value()) - grid[i]).norm(), 1e-7);
    EXPECT_TRUE(arm.CheckLimits(q.value()).ok());
    const Eigen::Vector3d n = PlatePose(chain, q.value()).linear().col(2);
    const double facing = std::acos(std::min(1.0, n.dot((cameras - grid[i]).normalized())));
    const auto plain = chain.SolvePosition(grid[i], chain.MidRange()).value();
    const Eigen::Vector3d n_plain = PlatePose(chain, plain.q).linear().col(2);
    const double facing_plain =
        std::acos(std::min(1.0, n_plain.dot((cameras - grid[i]).normalized())));
    EXPECT_LT(facing, 1.0) << "grid target " << i + 1;  // the limits may stop it short
    EXPECT_LT(facing, facing_plain - 0.2) << "grid target " << i + 1;
  }
}

TEST(SolvePresenting, SaysWhenTheTargetIsOutOfReach) {
  const DhChain chain(ReadArmModel(testing::SourcePath("data/testbed/arm.json")).value());
  const auto q =
      SolvePresenting(chain, Eigen::Vector3d(3, 0, 0), Eigen::Vector3d::Zero(), chain.MidRange());
  ASSERT_FALSE(q.ok());
  EXPECT_EQ(q.status().code(), StatusCode::kNoSolution);
}

}  // namespace
}  // namespace vgm
