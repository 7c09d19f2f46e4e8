#include "vgm/imaging/epipolar_match.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "imaging_fixtures.h"
#include "vgm/io/dataset.h"
#include "vgm/camera/projection.h"
#include "vgm/imaging/render.h"

namespace vgm {
namespace {

NominalSystem Testbed() {
  return *ReadNominalSystem(std::string(VGM_SOURCE_DIR) + "/data/testbed");
}

// The plate at `range` in front of the stereo pair, rendered by both cameras.
struct Pair {
  Rendering left, right;
};
Pair RenderPair(const NominalSystem& s, double range, double across, uint64_t seed) {
  const Eigen::Vector3d c = 0.5 * (s.left.c + s.right.c);
  const Eigen::Vector3d a = (s.left.a + s.right.a).normalized();
  const Eigen::Vector3d side = (s.right.c - s.left.c).normalized();
  const Eigen::Vector3d p = c + range * a + across * side;
  const Eigen::Isometry3d X_RoverPlate = testing::PlateFacing(p, c - p, 0.4);
  RenderOptions o;
  o.seed = seed;
  Pair pair{*RenderFiducial(s.left, X_RoverPlate, o), {}};
  o.seed = seed + 1;
  pair.right = *RenderFiducial(s.right, X_RoverPlate, o);
  return pair;
}

TEST(MatchAlongEpipolar, FindsThePlateCentreInTheRightImage) {
  const NominalSystem s = Testbed();
  int trial = 0;
  for (double range : {0.7, 1.0, 1.4}) {
    for (double across : {-0.1, 0.15}) {
      const Pair pair = RenderPair(s, range, across, uint64_t(++trial));
      ASSERT_TRUE(pair.left.uv_centre && pair.right.uv_centre);
      const auto match = MatchAlongEpipolar(pair.left.image, pair.right.image, s.left, s.right,
                                            *pair.left.uv_centre, {});
      ASSERT_TRUE(match.ok()) << range << ": " << match.status().message();
      EXPECT_LT((match->uv_right - *pair.right.uv_centre).norm(), 0.5) << range << "," << across;
      EXPECT_GT(match->score, 0.8);
      EXPECT_LT(match->second_score, match->score - 0.1);
      EXPECT_NEAR(match->range_m, range, 0.1 * range);
    }
  }
}

TEST(MatchAlongEpipolar, RefusesAWindowWithoutTexture) {
  const NominalSystem s = Testbed();
  GrayImage flat(s.left.width, s.left.height, 8);
  std::fill(flat.pixels.begin(), flat.pixels.end(), 120);
  const auto match = MatchAlongEpipolar(flat, flat, s.left, s.right,
                                        {s.left.width / 2.0, s.left.height / 2.0}, {});
  ASSERT_FALSE(match.ok());
  EXPECT_EQ(match.status().code(), StatusCode::kNoSolution);
  EXPECT_NE(match.status().message().find("no texture"), std::string::npos);
}

// Vertical stripes repeat along any roughly horizontal epipolar curve: several equal peaks.
TEST(MatchAlongEpipolar, RefusesRepeatedTextureAsAmbiguous) {
  const NominalSystem s = Testbed();
  GrayImage stripes(s.left.width, s.left.height, 8);
  for (int v = 0; v < stripes.height; ++v) {
    for (int u = 0; u < stripes.width; ++u) stripes.at(u, v) = (u / 8) % 2 ? 200 : 40;
  }
  const auto match = MatchAlongEpipolar(stripes, stripes, s.left, s.right,
                                        {s.left.width / 2.0 + 0.5, s.left.height / 2.0}, {});
  ASSERT_FALSE(match.ok());
  EXPECT_NE(match.status().message().find("ambiguous"), std::string::npos)
      << match.status().message();
}

TEST(MatchAlongEpipolar, RefusesAPixelOutsideTheImage) {
  const NominalSystem s = Testbed();
  GrayImage flat(s.left.width, s.left.height, 8);
  const auto match = MatchAlongEpipolar(flat, flat, s.left, s.right, {-3, 10}, {});
  ASSERT_FALSE(match.ok());
  EXPECT_EQ(match.status().code(), StatusCode::kInvalidInput);
}

TEST(EpipolarCurve, PassesThroughTheRightPixelOfEveryPointOnTheRay) {
  const NominalSystem s = Testbed();
  const Eigen::Vector3d p_Rover(0.84, -0.13, 0.04);
  const Eigen::Vector2d uv_left = *ProjectToPixel(s.left, p_Rover);
  const Eigen::Vector2d uv_right = *ProjectToPixel(s.right, p_Rover);
  const auto curve = EpipolarCurve(s.left, s.right, uv_left, 0.3, 5.0, 400);
  ASSERT_TRUE(curve.ok()) << curve.status().message();
  ASSERT_GT(curve->size(), 100u);
  // Distance from the right pixel to the polyline: the curve bends only slightly between
  // neighbouring points, so the chord passes within a small fraction of a pixel.
  double nearest = 1e9;
  for (size_t i = 0; i + 1 < curve->size(); ++i) {
    const Eigen::Vector2d a = (*curve)[i], b = (*curve)[i + 1];
    const double t = std::clamp((uv_right - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    nearest = std::min(nearest, (a + t * (b - a) - uv_right).norm());
  }
  EXPECT_LT(nearest, 0.05);
  EXPECT_FALSE(EpipolarCurve(s.left, s.right, uv_left, 5.0, 0.3, 10).ok());
}

}  // namespace
}  // namespace vgm
