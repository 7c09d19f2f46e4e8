#include "vgm/camera/linearize.h"

#include <gtest/gtest.h>

#include "test_models.h"
#include "vgm/camera/projection.h"

namespace vgm {
namespace {

TEST(LinearizeToCahv, MatchesTheVisionWorkbenchPublishedValues) {
  // visionworkbench TestCAHVOREModel.cxx, Linearize: 1024 x 1024 to 1024 x 1024.
  const auto cahv = LinearizeToCahv(testing::VwFisheye(), {1024, 1024});
  ASSERT_TRUE(cahv.ok()) << cahv.status().message();
  EXPECT_EQ(cahv->kind, CameraModelKind::kCahv);
  EXPECT_LE((cahv->c - Eigen::Vector3d(0.606185, -0.043367, -0.234891)).cwiseAbs().maxCoeff(),
            1e-5);
  EXPECT_LE((cahv->a - Eigen::Vector3d(0.712254, 0.0290096, 0.701322)).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LE((cahv->h - Eigen::Vector3d(358.009, 279.762, 354.175)).cwiseAbs().maxCoeff(), 1e-2);
  EXPECT_LE((cahv->v - Eigen::Vector3d(177.463, 13.6499, 548.543)).cwiseAbs().maxCoeff(), 1e-2);
}

TEST(LinearizeToCahv, KeepsTheCentreAndHasNoSkew) {
  const CameraModel model = testing::TestbedLeft();
  const auto cahv = LinearizeToCahv(model);
  ASSERT_TRUE(cahv.ok());
  EXPECT_NEAR(cahv->Theta(), -M_PI / 2, 1e-12);
  // The original's central ray images at the linear model's centre.
  const Ray ray = PixelToRay(model, {319.5, 239.5}).value();
  const Eigen::Vector2d uv = ProjectToPixel(*cahv, ray.origin_Rover + ray.direction_Rover).value();
  EXPECT_NEAR(uv.x(), 319.5, 1e-9);
  EXPECT_NEAR(uv.y(), 239.5, 1e-9);
}

TEST(LinearizeToCahv, RefusesAFieldOfViewItCannotSpan) {
  CameraModel wide = testing::VwFisheye(CahvoreType::kFisheye);
  const auto cahv = LinearizeToCahv(wide, {1024, 1024, false, 3.0});
  ASSERT_FALSE(cahv.ok());
  EXPECT_EQ(cahv.status().code(), StatusCode::kNoSolution);
}

}  // namespace
}  // namespace vgm
