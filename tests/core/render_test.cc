#include "vgm/imaging/render.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "imaging_fixtures.h"

namespace vgm {
namespace {

// No noise, no blur, black 0 and white 1 at full scale: pixel values are coverages.
RenderOptions Ideal() {
  RenderOptions o = testing::NoiseFree();
  o.blur_sigma_px = 0;
  o.exposure = 1;
  o.black_albedo = 0;
  o.white_albedo = 1;
  return o;
}

// The plate 0.8 m in front of the test pinhole, facing it, under `options`.
Rendering RenderFacingPlate(const RenderOptions& options) {
  return RenderFiducial(testing::Pinhole(),
                        testing::PlateFacing({0.8, 0, 0}, -Eigen::Vector3d::UnitX()), options)
      .value();
}

// The white coverage of a row across a vertical boundary line measures where the line is: the
// renderer's anti-aliasing must put it where the camera model does.
TEST(RenderFiducial, PutsTheEdgesWhereTheCameraModelDoes) {
  const CameraModel camera = testing::Pinhole();
  for (double dy : {0.0, 0.0003, 0.0007, 0.00113}) {
    const auto X = testing::PlateFacing({0.8, dy, 0.0}, -Eigen::Vector3d::UnitX());
    const auto r = RenderFiducial(camera, X, Ideal()).value();
    ASSERT_TRUE(r.uv_centre && r.facing);
    const double cu = r.uv_centre->x();
    // The plate's y runs along -v: the row below the centre has plate y < 0, white for x > 0.
    const int v = int(r.uv_centre->y()) + 6;
    const int a = int(cu) - 8, b = int(cu) + 8;
    double white = 0;
    for (int u = a; u <= b; ++u) white += r.image.at(u, v) / 65535.0;
    EXPECT_NEAR(white, (b + 0.5) - cu, 0.005) << "dy " << dy;
  }
}

TEST(RenderFiducial, IsDeterministicForASeed) {
  const CameraModel camera = testing::Pinhole();
  const auto X = testing::PlateFacing({0.8, 0.01, -0.02}, -Eigen::Vector3d::UnitX(), 0.3);
  RenderOptions o;
  o.seed = 7;
  const auto a = RenderFiducial(camera, X, o).value();
  const auto b = RenderFiducial(camera, X, o).value();
  o.seed = 8;
  const auto c = RenderFiducial(camera, X, o).value();
  EXPECT_EQ(a.image.pixels, b.image.pixels);
  EXPECT_NE(a.image.pixels, c.image.pixels);
}

TEST(RenderFiducial, HidesTheAskedShareOfThePlate) {
  const CameraModel camera = testing::Pinhole();
  const auto X = testing::PlateFacing({0.6, 0.0, 0.0}, -Eigen::Vector3d::UnitX(), 0.4);
  for (double fraction : {0.1, 0.3, 0.6}) {
    RenderOptions o;
    o.occlusion_fraction = fraction;
    o.occlusion_angle = 1.0;
    const auto r = RenderFiducial(camera, X, o).value();
    EXPECT_NEAR(r.occluded_fraction, fraction, 0.03);
    EXPECT_GT(r.plate_area_px, 1500);  // 40 mm at 0.6 m with f = 600: 40 x 40 px
  }
}

TEST(RenderFiducial, SeesTheBackOfAPlateFacingAway) {
  const CameraModel camera = testing::Pinhole();
  const auto r =
      RenderFiducial(camera, testing::PlateFacing({0.8, 0, 0}, Eigen::Vector3d::UnitX()), Ideal())
          .value();
  EXPECT_FALSE(r.facing);
}

TEST(RenderFiducial, SaturatesLikeASensor) {
  RenderOptions o;
  o.exposure = 4;
  const Rendering r = RenderFacingPlate(o);
  size_t full = 0;
  for (uint16_t p : r.image.pixels) full += p == 255;
  EXPECT_GT(full, r.image.pixels.size() / 2);
}

TEST(RenderFiducial, WritesATwelveBitSensorAsSixteenBitWithItsPrecision) {
  RenderOptions o;
  o.bit_depth = 12;
  const Rendering r = RenderFacingPlate(o);
  EXPECT_EQ(r.image.bit_depth, 16);
  EXPECT_EQ(r.image.significant_bits, 12);
  std::set<uint16_t> levels;
  for (uint16_t p : r.image.pixels) {
    const double level = p * 4095.0 / 65535.0;         // each sample one of 4096 levels, scaled up
    ASSERT_NEAR(level, std::round(level), 0.04) << p;  // 16-bit rounding: 1/32 of a level
    levels.insert(p);
  }
  EXPECT_GT(levels.size(), 256u);  // finer than 8 bits
}

TEST(RenderFiducial, RefusesOptionsOutOfRangeNamingTheField) {
  const CameraModel camera = testing::Pinhole();
  const auto X = testing::PlateFacing({0.8, 0, 0}, -Eigen::Vector3d::UnitX());
  RenderOptions o;
  o.bit_depth = 10;
  auto r = RenderFiducial(camera, X, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("bit_depth"), std::string::npos);
  o = RenderOptions{};
  o.white_albedo = 1.5;
  r = RenderFiducial(camera, X, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("white_albedo"), std::string::npos);
  o = RenderOptions{};
  o.occlusion_fraction = 1;
  EXPECT_EQ(RenderFiducial(camera, X, o).status().code(), StatusCode::kInvalidInput);
}

}  // namespace
}  // namespace vgm
