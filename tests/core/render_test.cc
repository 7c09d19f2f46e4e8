#include "vgm/imaging/render.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "imaging_fixtures.h"
#include "science_fixtures.h"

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

// The share of a disc of unit radius on the side x < u of a line.
double DiscShareBelow(double u) {
  if (u <= -1) return 0;
  if (u >= 1) return 1;
  return 1 - (std::acos(u) - u * std::sqrt(1 - u * u)) / M_PI;
}

// A box whose face, seen from `p` toward the sun, lies `depth` away along the sun and `offset`
// away across it along `across`: points p + x across with x > offset are in its shadow.
SolidBox EdgeCaster(const Eigen::Vector3d& p, const Eigen::Vector3d& to_sun,
                    const Eigen::Vector3d& across, double depth, double offset) {
  SolidBox box;
  box.X_RoverBox.linear() << across, to_sun, to_sun.cross(across);
  box.half_extent = {0.5, 0.0005, 0.5};
  box.X_RoverBox.translation() = p + depth * to_sun + (offset + 0.5) * across;
  return box;
}

// The sun is a disc: a point near a caster's edge sees the share of it the edge leaves, which
// grows from 0 to 1 across a penumbra as wide as the disc seen at the caster's distance.
TEST(SunShare, FollowsTheShareOfTheDiscAnEdgeLeaves) {
  Sun sun;
  sun.to_sun_Rover = Eigen::Vector3d(0.3, -0.2, -1).normalized();
  const Eigen::Vector3d across = sun.to_sun_Rover.unitOrthogonal();
  const double depth = 0.4, half_width = depth * std::tan(sun.angular_radius);
  sun.casters_Rover = {EdgeCaster(Eigen::Vector3d::Zero(), sun.to_sun_Rover, across, depth, 0)};
  double previous = 1, error = 0;
  for (int i = -30; i <= 30; ++i) {
    const double x = 1.5 * half_width * i / 20.0;
    const double share = SunShare(sun, x * across);
    const double exact = DiscShareBelow(-x / half_width);
    EXPECT_NEAR(share, exact, 1.5 / kSunRays) << x;
    EXPECT_LE(share, previous) << x;  // darker the deeper into the shadow
    error += std::abs(share - exact) / 61;
    previous = share;
  }
  EXPECT_LT(error, 0.5 / kSunRays);
  EXPECT_EQ(SunShare(sun, -2 * half_width * across), 1);
  EXPECT_EQ(SunShare(sun, 2 * half_width * across), 0);
  // A point sun casts a hard shadow; a caster behind the point casts none.
  sun.angular_radius = 0;
  EXPECT_EQ(SunShare(sun, -1e-6 * across), 1);
  EXPECT_EQ(SunShare(sun, 1e-6 * across), 0);
  sun.casters_Rover = {EdgeCaster(Eigen::Vector3d::Zero(), sun.to_sun_Rover, across, -depth, -1)};
  EXPECT_EQ(SunShare(sun, Eigen::Vector3d::Zero()), 1);
}

// An arm link's shadow on the plate: the shaded white square is lit by the sky alone, the lit one
// by the sky and the sun at its incidence, and the pixels across the edge are the sun's penumbra
// at the link's distance integrated over each pixel.
TEST(RenderFiducial, CastsALinksShadowWithTheSunsPenumbra) {
  const Eigen::Vector3d p0(0.8, 0, 0);
  const auto X = testing::PlateFacing(p0, -Eigen::Vector3d::UnitX());
  const Eigen::Vector3d across = X.linear().col(0);  // the plate's x: the image's u
  const double edge_x = 0.01;                        // m, across the white square at x > 0, y < 0
  for (double depth : {0.02, 0.5}) {
    RenderOptions o = Ideal();
    o.sun.emplace();
    o.sun->to_sun_Rover = Eigen::Vector3d(-1, 0, -1).normalized();  // toward the camera, up
    o.sun->ambient = 0.3;
    o.sun->casters_Rover = {EdgeCaster(p0, o.sun->to_sun_Rover, across, depth, edge_x)};
    const Rendering r = RenderFacingPlate(o);
    const double cos_i = std::sqrt(0.5), lit = 0.3 + 0.7 * cos_i;
    const double px_per_m = 600 / 0.8;
    const double half_width_px = depth * std::tan(o.sun->angular_radius) * px_per_m;
    const int v = int(std::lround(r.uv_centre->y())) + 8;  // through the white square, y < 0
    for (int u = int(r.uv_centre->x()) + 2; u <= int(r.uv_centre->x()) + 13; ++u) {
      // The pixel's mean light: the penumbra's profile averaged over its width.
      double mean = 0;
      constexpr int kSteps = 400;
      for (int k = 0; k < kSteps; ++k) {
        const double x_px = u - 0.5 + (k + 0.5) / kSteps - r.uv_centre->x();
        const double share = DiscShareBelow((edge_x * px_per_m - x_px) / half_width_px);
        mean += (0.3 + 0.7 * cos_i * share) / kSteps;
      }
      const double value = r.image.at(u, v) / 65535.0;
      EXPECT_NEAR(value, mean, 0.02 * lit) << "depth " << depth << " u " << u;
    }
    // Well inside each white square: the sky alone, and the sky and the sun.
    const int u_shaded = int(r.uv_centre->x()) + 13, u_lit = int(r.uv_centre->x()) - 8;
    EXPECT_NEAR(r.image.at(u_shaded, v) / 65535.0, 0.3, 1e-3);
    EXPECT_NEAR(r.image.at(u_lit, int(std::lround(r.uv_centre->y())) - 8) / 65535.0, lit, 1e-3);
  }
}

// The links as casters: one box along each skeleton segment but the plate's mount, centred on
// it, as long as it, and a link's shadow falls on a plate point only when the link lies between
// the point and the sun.
TEST(ArmLinkBoxes, LieAlongTheSkeletonButThePlatesMount) {
  const DhChain chain(testing::TestbedSystem().arm);
  const Eigen::VectorXd q = chain.MidRange();
  const std::vector<Eigen::Vector3d> skeleton = chain.SkeletonPoints(q);
  const std::vector<SolidBox> boxes = ArmLinkBoxes(chain, q, 0.06, 0.04);
  size_t segments = 0;
  for (size_t i = 0; i + 2 < skeleton.size(); ++i) {
    if ((skeleton[i + 1] - skeleton[i]).norm() < 0.01) continue;
    ASSERT_LT(segments, boxes.size());
    const SolidBox& box = boxes[segments++];
    EXPECT_LT((box.X_RoverBox.translation() - 0.5 * (skeleton[i] + skeleton[i + 1])).norm(), 1e-12);
    EXPECT_NEAR(2 * box.half_extent.x(), (skeleton[i + 1] - skeleton[i]).norm(), 1e-12);
    EXPECT_NEAR((box.X_RoverBox.linear().transpose() * box.X_RoverBox.linear() -
                 Eigen::Matrix3d::Identity())
                    .norm(),
                0, 1e-12);
    EXPECT_EQ(box.half_extent.tail<2>(), Eigen::Vector2d(0.03, 0.02));
  }
  EXPECT_EQ(boxes.size(), segments);
  ASSERT_FALSE(boxes.empty());
  // Seen from just past a link's middle, the sun behind the link is hidden and the one opposite
  // is not.
  Sun sun;
  sun.casters_Rover = boxes;
  const SolidBox& link = boxes.back();
  const Eigen::Vector3d across = link.X_RoverBox.linear().col(1);
  const Eigen::Vector3d p = link.X_RoverBox.translation() + 0.3 * across;
  sun.to_sun_Rover = -across;
  EXPECT_EQ(SunShare(sun, p), 0);
  sun.to_sun_Rover = across;
  EXPECT_EQ(SunShare(sun, p), 1);
}

// A box spanning x0..x1 (in front of the test pinhole, along its axis), y0..y1 and z0..z1.
SolidBox BoxBetween(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  SolidBox box;
  box.X_RoverBox.translation() = 0.5 * (lo + hi);
  box.half_extent = 0.5 * (hi - lo);
  return box;
}

double Value(const Rendering& r, int u, int v) { return r.image.at(u, v) / 65535.0; }

// Without a sun a face is lit by the fixed light from above, ahead and to the right; the face
// toward the test pinhole (normal -x) faces away from it and gets the ambient share alone.
constexpr double kFacingPinholeRadiance = 0.45 * 0.35;

// A link between the camera and the plate hides the plate where it covers it, and nothing else
// changes: the half of the plate it leaves is as it was without the link.
TEST(RenderFiducial, DrawsALinkInFrontOfThePlateAndHidesWhatItCovers) {
  const RenderOptions plain = Ideal();
  RenderOptions o = plain;
  // Its near face 0.5 m away, its edge on the ray through the plate's centre.
  o.links_Rover = {BoxBetween({0.5, 0, -0.2}, {0.52, 0.3, 0.2})};
  const Rendering with = RenderFacingPlate(o), without = RenderFacingPlate(plain);
  ASSERT_TRUE(with.uv_centre);
  EXPECT_NEAR(with.links_hidden_fraction, 0.5, 0.01);
  EXPECT_EQ(with.occluded_fraction, 0);
  EXPECT_NEAR(with.plate_area_px, without.plate_area_px, 1e-9);
  const int cu = int(std::lround(with.uv_centre->x())), cv = int(std::lround(with.uv_centre->y()));
  for (int v = cv - 30; v <= cv + 30; v += 3) {
    for (int u = cu - 40; u <= cu - 2; ++u) {
      ASSERT_EQ(with.image.at(u, v), without.image.at(u, v)) << u << "," << v;
    }
    for (int u = cu + 1; u <= cu + 40; ++u) {
      ASSERT_NEAR(Value(with, u, v), kFacingPinholeRadiance, 1e-4) << u << "," << v;
    }
  }
}

// Behind the plate a link shows around it, and the plate is drawn over it unchanged.
TEST(RenderFiducial, DrawsALinkBehindThePlateOnlyAroundIt) {
  const RenderOptions plain = Ideal();
  RenderOptions o = plain;
  o.links_Rover = {BoxBetween({0.9, -0.2, -0.2}, {1.0, 0.2, 0.2})};
  const Rendering with = RenderFacingPlate(o), without = RenderFacingPlate(plain);
  ASSERT_TRUE(with.uv_centre);
  EXPECT_EQ(with.links_hidden_fraction, 0);
  const int cu = int(std::lround(with.uv_centre->x())), cv = int(std::lround(with.uv_centre->y()));
  // The plate is 40 mm at 0.8 m: 30 px across.
  for (int v = cv - 13; v <= cv + 13; ++v) {
    for (int u = cu - 13; u <= cu + 13; ++u) {
      ASSERT_EQ(with.image.at(u, v), without.image.at(u, v)) << u << "," << v;
    }
  }
  EXPECT_NEAR(Value(with, cu + 40, cv), kFacingPinholeRadiance, 1e-4);
  EXPECT_NEAR(Value(with, cu, cv - 40), kFacingPinholeRadiance, 1e-4);
}

// A link's edge is anti-aliased where the camera model puts it: the pixel it crosses mixes the
// ground and the link by the share it covers, to the lattice's 1/21 px.
TEST(RenderFiducial, PutsALinksEdgeWhereTheCameraModelDoes) {
  const CameraModel camera = testing::Pinhole();
  Eigen::Isometry3d behind = Eigen::Isometry3d::Identity();
  behind.translation() = Eigen::Vector3d(-5, 0, 0);
  for (double u_edge : {300.3, 300.5, 300.77}) {
    const double y_edge = (u_edge - 319.5) * 0.5 / 600;  // the near face is 0.5 m away
    RenderOptions o = Ideal();
    const Rendering ground = RenderFiducial(camera, behind, o).value();
    o.links_Rover = {BoxBetween({0.5, y_edge, -0.2}, {0.52, 0.3, 0.2})};
    const Rendering with = RenderFiducial(camera, behind, o).value();
    for (int v = 200; v < 280; v += 7) {
      const int u = int(std::lround(u_edge));
      const double share = u + 0.5 - u_edge;  // of pixel u covered by the link
      const double expected = (1 - share) * Value(ground, u, v) + share * kFacingPinholeRadiance;
      EXPECT_NEAR(Value(with, u, v), expected,
                  std::abs(Value(ground, u, v) - kFacingPinholeRadiance) / 21 + 1e-4)
          << "edge at " << u_edge << ", row " << v;
      EXPECT_EQ(with.image.at(u - 1, v), ground.image.at(u - 1, v));
      EXPECT_NEAR(Value(with, u + 1, v), kFacingPinholeRadiance, 1e-4);
    }
  }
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
  o = RenderOptions{};
  o.sun.emplace();
  o.sun->to_sun_Rover.setZero();
  r = RenderFiducial(camera, X, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("sun.to_sun_Rover"), std::string::npos);
  o.sun->to_sun_Rover = -Eigen::Vector3d::UnitZ();
  o.sun->casters_Rover.resize(2);
  o.sun->casters_Rover[1].half_extent.x() = -0.1;
  r = RenderFiducial(camera, X, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("sun.casters_Rover[1]"), std::string::npos);
  o = RenderOptions{};
  o.links_Rover.resize(1);
  o.links_Rover[0].X_RoverBox.translation().x() = NAN;
  r = RenderFiducial(camera, X, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("links_Rover[0]"), std::string::npos);
}

}  // namespace
}  // namespace vgm
