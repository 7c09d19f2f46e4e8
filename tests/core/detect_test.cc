#include "vgm/imaging/detect.h"

#include <gtest/gtest.h>

#include <iostream>
#include <random>

#include "imaging_fixtures.h"
#include "test_models.h"
#include "vgm/camera/projection.h"
#include "vgm/imaging/render.h"

namespace vgm {
namespace {

// Renders the plate and detects it from a prediction `offset_px` off; the error in px.
struct Trial {
  Rendering rendering;
  StatusOr<FiducialDetection> detection = InvalidInput("not run");
  double error() const { return (detection.value().uv - *rendering.uv_centre).norm(); }
};

Trial RenderAndDetect(const CameraModel& camera, const Eigen::Isometry3d& X_RoverPlate,
                      const RenderOptions& options, const Eigen::Vector2d& offset_px = {0, 0},
                      bool use_near = true) {
  Trial t{RenderFiducial(camera, X_RoverPlate, options).value()};
  DetectOptions detect;
  if (use_near) detect.near = *t.rendering.uv_centre + offset_px;
  t.detection = DetectFiducial(t.rendering.image, detect);
  return t;
}

// The detector on a rendered view kept in tests/core/data, started at `near`; a file that cannot
// be read is its status (not the detector's refusal).
StatusOr<FiducialDetection> DetectInTestImage(const std::string& name,
                                              const Eigen::Vector2d& near) {
  const auto image = ReadPng(std::string(VGM_SOURCE_DIR) + "/tests/core/data/" + name);
  if (!image.ok()) return image.status();
  return DetectFiducial(image.value(), {near, 40.0});
}

TEST(DetectFiducial, FindsTheCentreToAHundredthOfAPixelOnAnIdealImage) {
  const CameraModel camera = testing::Pinhole();
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> unit(0, 1);
  for (int i = 0; i < 12; ++i) {
    const Eigen::Vector3d p(0.8, 0.02 * (unit(rng) - 0.5), 0.02 * (unit(rng) - 0.5));
    RenderOptions o = testing::NoiseFree();
    o.seed = uint64_t(i);
    const Trial t = RenderAndDetect(
        camera, testing::PlateFacing(p, -Eigen::Vector3d::UnitX(), M_PI * unit(rng)), o);
    ASSERT_TRUE(t.detection.ok()) << t.detection.status().message();
    EXPECT_LT(t.error(), 0.01) << "trial " << i;
    EXPECT_GT(t.detection->confidence, 0.8);
  }
}

TEST(DetectFiducial, StaysAccurateToSixtyDegreesOfTilt) {
  const CameraModel camera = testing::Pinhole();
  for (double tilt_deg : {20.0, 40.0, 50.0, 60.0}) {
    for (double roll : {0.3, 1.2}) {
      RenderOptions o;
      o.seed = uint64_t(tilt_deg + 10 * roll);
      const Trial t =
          RenderAndDetect(camera,
                          testing::PlateFacing({0.5, 0.01, -0.01}, -Eigen::Vector3d::UnitX(), roll,
                                               tilt_deg * M_PI / 180),
                          o);
      ASSERT_TRUE(t.detection.ok()) << tilt_deg << " deg: " << t.detection.status().message();
      EXPECT_LT(t.error(), 0.1) << tilt_deg << " deg";
    }
  }
}

// Through the Vision Workbench fisheye (CAHVORE, moving entrance pupil), across the field.
TEST(DetectFiducial, StaysAccurateThroughAFisheye) {
  const CameraModel camera = testing::VwFisheye();
  const Eigen::Vector3d h = (camera.h - camera.h.dot(camera.a) * camera.a).normalized();
  const Eigen::Vector3d v = (camera.v - camera.v.dot(camera.a) * camera.a).normalized();
  int tried = 0;
  for (double across : {-0.6, 0.0, 0.6}) {
    for (double down : {-0.5, 0.4}) {
      const Eigen::Vector3d p = camera.c + 0.45 * (camera.a + across * h + down * v).normalized();
      RenderOptions o;
      o.seed = uint64_t(++tried);
      const Trial t = RenderAndDetect(camera, testing::PlateFacing(p, camera.c - p, 0.5), o);
      ASSERT_TRUE(t.detection.ok())
          << across << "," << down << ": " << t.detection.status().message();
      EXPECT_LT(t.error(), 0.1) << across << "," << down;
    }
  }
}

TEST(DetectFiducial, ReadsSixteenBitImagesAsWellAsEightBit) {
  const CameraModel camera = testing::Pinhole();
  for (int depth : {8, 12, 16}) {
    RenderOptions o;
    o.bit_depth = depth;
    o.exposure = 0.5;
    const Trial t = RenderAndDetect(
        camera, testing::PlateFacing({0.7, 0.003, 0.004}, -Eigen::Vector3d::UnitX(), 0.7), o);
    ASSERT_TRUE(t.detection.ok()) << t.detection.status().message();
    EXPECT_LT(t.error(), 0.05) << depth << " bit";
  }
}

// A plate 13 px across at 1.8 m (quadrants of 6-7 px): at some turns the fit window around the
// centre leaves fewer than three pixels of a quadrant clear of both lines (refused before, "a
// quadrant has too few pixels to measure"), so the noise and the quadrant levels are measured
// out to the plate's border.
TEST(DetectFiducial, FindsASmallPlateMeasuringItsNoiseOutToItsBorder) {
  const CameraModel camera = testing::Pinhole();
  for (double roll : {0.1, 0.4, 0.7, 1.0, 1.3}) {
    RenderOptions o;
    o.seed = 18;
    const Trial t = RenderAndDetect(
        camera, testing::PlateFacing({1.8, 0.01, -0.01}, -Eigen::Vector3d::UnitX(), roll), o);
    ASSERT_TRUE(t.detection.ok()) << "roll " << roll << ": " << t.detection.status().message();
    EXPECT_LT(t.error(), 0.05) << "roll " << roll;
  }
}

TEST(DetectFiducial, StartsFromAPredictionTwentyPixelsOffOrFromNothing) {
  const CameraModel camera = testing::Pinhole();
  const auto X = testing::PlateFacing({0.8, -0.05, 0.03}, -Eigen::Vector3d::UnitX(), 0.2);
  for (const Eigen::Vector2d offset : {Eigen::Vector2d(20, 0), Eigen::Vector2d(-14, 14)}) {
    const Trial t = RenderAndDetect(camera, X, RenderOptions{}, offset);
    ASSERT_TRUE(t.detection.ok()) << t.detection.status().message();
    EXPECT_LT(t.error(), 0.05);
  }
  const Trial whole = RenderAndDetect(camera, X, RenderOptions{}, {0, 0}, false);
  ASSERT_TRUE(whole.detection.ok()) << whole.detection.status().message();
  EXPECT_LT(whole.error(), 0.05);
}

TEST(DetectFiducial, IsRobustToUnevenLightBlurAndNoise) {
  const CameraModel camera = testing::Pinhole();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(0, 1);
  double sum = 0;
  int detected = 0;
  for (int i = 0; i < 20; ++i) {
    const RenderOptions o = RandomConditions(rng, {0.0, 0.0, 0.0});
    const Eigen::Vector3d p(0.6 + 0.4 * unit(rng), 0.1 * (unit(rng) - 0.5),
                            0.1 * (unit(rng) - 0.5));
    const Trial t =
        RenderAndDetect(camera, testing::PlateFacing(p, -p, 3 * unit(rng), 0.8 * unit(rng)), o);
    if (!t.detection.ok()) continue;
    ++detected;
    sum += t.error();
    EXPECT_LT(t.error(), 0.2);
  }
  EXPECT_GE(detected, 18);
  EXPECT_LT(sum / detected, 0.05);
}

// A shadow edge across the plate: the detector allows for it (and is accurate) or refuses; it
// never returns a point pulled off by the shade.
TEST(DetectFiducial, AllowsForAShadowEdgeAcrossThePlateOrRefuses) {
  const CameraModel camera = testing::Pinhole();
  const auto X = testing::PlateFacing({0.6, 0.004, -0.002}, -Eigen::Vector3d::UnitX(), 0.3);
  int detected = 0, modelled = 0, trials = 0;
  for (double offset_mm : {-10.0, -6.0, -3.0, 3.0, 6.0, 10.0}) {
    for (double angle : {0.5, 2.0, 4.0}) {
      RenderOptions o;
      o.seed = uint64_t(++trials);
      o.shadow = true;
      o.shadow_normal = Eigen::Vector2d(std::cos(angle), std::sin(angle));
      o.shadow_offset = offset_mm / 1000;
      o.shadow_factor = 0.3;
      const Trial t = RenderAndDetect(camera, X, o);
      if (!t.detection.ok()) {
        EXPECT_EQ(t.detection.status().code(), StatusCode::kNoSolution);
        continue;
      }
      ++detected;
      modelled += t.detection->shadow_edge;
      EXPECT_LT(t.error(), 0.1) << offset_mm << " mm, " << angle << " rad";
    }
  }
  std::cout << detected << " of " << trials << " shadowed plates found, " << modelled
            << " with the shade modelled\n";
  // A shade edge through the centre's neighbourhood is found with the shade modelled; one that
  // runs along a boundary line is refused.
  EXPECT_GE(detected, 2 * trials / 3);
  EXPECT_GE(modelled, trials / 2);
}

// A straight shade across the centre through two opposite quadrants puts one of the others
// wholly in shade. A dark square in shade (the edge crossing both bright ones) is found to the
// accuracy of an unshaded plate, with the centre's standard error reported; a bright square in
// shade (the edge over the dark ones, all but invisible) is found or refused, never returned off.
TEST(DetectFiducial, FindsAPlateWithADarkSquareWhollyInShade) {
  const CameraModel camera = testing::Pinhole();
  const auto X = testing::PlateFacing({0.6, 0.004, -0.002}, -Eigen::Vector3d::UnitX(), 0.3);
  int trials = 0;
  for (double diagonal : {M_PI / 4, 3 * M_PI / 4, 5 * M_PI / 4, 7 * M_PI / 4}) {
    // The plate's dark squares are x > 0, y > 0 and x < 0, y < 0.
    const bool dark_in_shade = std::abs(std::sin(diagonal) - std::cos(diagonal)) < 0.1;
    for (double factor : {0.25, 0.45}) {
      RenderOptions o;
      o.seed = uint64_t(++trials);
      o.shadow = true;
      o.shadow_normal = Eigen::Vector2d(std::cos(diagonal + 0.1), std::sin(diagonal + 0.1));
      o.shadow_offset = 0.0005;
      o.shadow_factor = factor;
      const Trial t = RenderAndDetect(camera, X, o);
      if (!dark_in_shade && !t.detection.ok()) {
        EXPECT_EQ(t.detection.status().code(), StatusCode::kNoSolution);
        continue;
      }
      ASSERT_TRUE(t.detection.ok())
          << diagonal << " rad, f " << factor << ": " << t.detection.status().message();
      EXPECT_TRUE(t.detection->shadow_edge);
      EXPECT_LT(t.error(), 0.05) << diagonal << " rad, f " << factor;
      EXPECT_GT(t.detection->uv_sigma_px, 0);
      EXPECT_LT(t.detection->uv_sigma_px, 0.05);
    }
  }
}

// A shade whose edge runs along a boundary line through the centre (vgm render --shadow draws
// one): the line's step and the shade's are one, which the general shaded form cannot separate.
// Each of the four half-planes, two shade factors: every plate is found within 0.1 px or
// refused, and those with the edge along the plate's x line, where the fit without a shade
// leaves the window unexplained, are found within 0.05 px by the form with the edge parallel to
// the line (they were refused, "46 % of the pixels ... do not fit"). Along the y line the general
// form is taken (2 of 4 are found 0.06-0.07 px off, one is refused: docs/imaging.md).
TEST(DetectFiducial, FindsAPlateWithAShadowEdgeAlongABoundaryLine) {
  const CameraModel camera = testing::Pinhole();
  const auto X = testing::PlateFacing({0.6, 0.004, -0.002}, -Eigen::Vector3d::UnitX(), 0.3);
  int trials = 0;
  for (const Eigen::Vector2d& normal : {Eigen::Vector2d(1, 0), Eigen::Vector2d(0, 1),
                                        Eigen::Vector2d(-1, 0), Eigen::Vector2d(0, -1)}) {
    for (double factor : {0.3, 0.5}) {
      RenderOptions o;
      o.seed = uint64_t(++trials);
      o.shadow = true;
      o.shadow_normal = normal;
      o.shadow_offset = 0;
      o.shadow_factor = factor;
      const Trial t = RenderAndDetect(camera, X, o);
      const bool along_x_line = normal.x() == 0;
      if (!along_x_line && !t.detection.ok()) {
        EXPECT_EQ(t.detection.status().code(), StatusCode::kNoSolution);
        continue;
      }
      ASSERT_TRUE(t.detection.ok())
          << normal.transpose() << ", f " << factor << ": " << t.detection.status().message();
      EXPECT_TRUE(t.detection->shadow_edge);
      EXPECT_LT(t.error(), along_x_line ? 0.05 : 0.1) << normal.transpose() << ", f " << factor;
      EXPECT_LT(t.detection->uv_sigma_px, 0.05);
    }
  }
}

// Two rendered views (vgm detect-sweep data/testbed --poses 200 --blank 0 --seed 1 --shadow 1
// --occlusion 0, the right hazcam of poses 86 and 154) where the shade's edge crosses near the
// centre within its blur of a boundary line, where the line's step and the shade's can trade
// places. Until 2026-12-18 every such shade was dropped: pose 86 was then refused ("40 % of the
// pixels ... do not fit"). Its free fit's edge is now kept, as no shade along a line explains
// the window nearly as well with the centre elsewhere. In pose 154 one does (the free fit, kept,
// was 0.21 px off): it is refused, or found within 0.1 px. Centres: the plate's exact image.
TEST(DetectFiducial, KeepsAShadeAlongABoundaryLineUnlessAnotherExplainsTheCentreElsewhere) {
  const Eigen::Vector2d kept_truth(274.45475, 405.64251);
  const auto found = DetectInTestImage("shade_along_line_kept.png", kept_truth);
  ASSERT_TRUE(found.ok()) << found.status().message();
  EXPECT_TRUE(found->shadow_edge);
  EXPECT_LT((found->uv - kept_truth).norm(), 0.05) << found->uv.transpose();

  const Eigen::Vector2d ambiguous_truth(232.46703, 317.78934);
  const auto other = DetectInTestImage("shade_along_line_ambiguous.png", ambiguous_truth);
  if (other.ok()) {
    EXPECT_LT((other->uv - ambiguous_truth).norm(), 0.1) << other->uv.transpose();
  } else {
    EXPECT_EQ(other.status().code(), StatusCode::kNoSolution);
  }
}

// A bright square wholly in deep shade (f 0.2, its edge over the dark squares) under a dim
// exposure: the shaded pair's contrast is a few noise sigmas, the lit pair's far more. The
// strength asked of the saddle is the lit pair's, so the plate is found, and accurately.
TEST(DetectFiducial, FindsAPlateWhoseBrightSquareIsWhollyInDeepShade) {
  const CameraModel camera = testing::Pinhole();
  int found = 0;
  for (int trial = 0; trial < 6; ++trial) {
    RenderOptions o;
    o.seed = uint64_t(40 + trial);
    o.exposure = 0.35;
    o.read_noise = 0.01;
    o.shadow = true;
    o.shadow_normal = Eigen::Vector2d(-1, 1).normalized();  // the square at x < 0 < y
    o.shadow_offset = 0.002;
    o.shadow_factor = 0.2;
    const Trial t = RenderAndDetect(
        camera, testing::PlateFacing({0.6, 0.003, -0.002}, -Eigen::Vector3d::UnitX(), 0.2 * trial),
        o);
    if (!t.detection.ok()) {
      EXPECT_EQ(t.detection.status().code(), StatusCode::kNoSolution);
      EXPECT_EQ(t.detection.status().message().find("times the noise"), std::string::npos)
          << t.detection.status().message();
      continue;
    }
    ++found;
    EXPECT_LT(t.error(), 0.1) << "trial " << trial;
  }
  EXPECT_GE(found, 4);
}

// A rendered view (vgm simulate data/testbed --images --seed 1, grid pose 64, right hazcam)
// where a faint edge nearly along a boundary line fitted as a shade (f 0.89) and, once the
// crossings were left out, pulled the centre 0.64 px along that line. The plate centre's exact
// image through the true camera is (181.882, 289.143).
TEST(DetectFiducial, AShadeThatIsNotRealDoesNotMoveTheCentre) {
  const Eigen::Vector2d truth(181.882, 289.143);
  const auto found = DetectInTestImage("weak_false_shade.png", truth);
  if (found.ok()) {
    EXPECT_LT((found->uv - truth).norm(), 0.1) << found->uv.transpose();
  } else {
    EXPECT_EQ(found.status().code(), StatusCode::kNoSolution);
  }
}

// A rendered view (vgm simulate data/testbed --images --seed 5, grid pose 94, left hazcam, the
// take that was detected) where the plate's top border meets the boundary line between a dark
// and a lit square (at 411.9, 169.4) above a plate whose own centre (near 411.6, 185.9) the
// pixels fix too loosely. The 6 px look refuses that junction as a T; a wider look, once taken
// there too, found two lines and the shaded checker explained them: the detection was 16.6 px
// off. A wider look is taken only where no lines were found.
TEST(DetectFiducial, RefusesAPlateBorderMeetingABoundaryLineHoweverWideItLooks) {
  const auto image =
      ReadPng(std::string(VGM_SOURCE_DIR) + "/tests/core/data/plate_border_junction.png");
  ASSERT_TRUE(image.ok()) << image.status().message();
  const Eigen::Vector2d junction(411.9, 169.4), centre(411.6, 185.9);
  const auto found = DetectFiducial(image.value(), {Eigen::Vector2d(406, 178), 40.0});
  if (found.ok()) {
    EXPECT_LT((found->uv - centre).norm(), 1.0) << found->uv.transpose();
  } else {
    EXPECT_EQ(found.status().code(), StatusCode::kNoSolution);
  }
  // Around the junction alone there is nothing to find.
  const auto at_junction = DetectFiducial(image.value(), {junction, 6.0});
  EXPECT_FALSE(at_junction.ok()) << at_junction->uv.transpose();
}

// Where a link's face and the ground behind the plate continue its checker past an edge, the
// edge's midpoint is a saddle too, half a side from the centre, and its window half the scene's
// (detect-sweep images: all-shadowed seed 2 pose 89, arm shadow seed 3 pose 177). There the
// print's contrast falls along a line to the scene's: the midpoint is refused, and the centre
// found when it can be.
TEST(DetectFiducial, RefusesAnEdgesMidpointWhereTheSceneContinuesTheChecker) {
  const Eigen::Vector2d truth(476.01739, 257.14373), midpoint(456.86, 254.60);
  const auto found = DetectInTestImage("edge_midpoint_refused.png", truth);
  if (found.ok()) {
    EXPECT_LT((found->uv - truth).norm(), 0.1) << found->uv.transpose();
  } else {
    EXPECT_EQ(found.status().code(), StatusCode::kNoSolution);
  }
  const auto image =
      ReadPng(std::string(VGM_SOURCE_DIR) + "/tests/core/data/edge_midpoint_refused.png");
  ASSERT_TRUE(image.ok()) << image.status().message();
  const auto at_midpoint = DetectFiducial(image.value(), {midpoint, 4.0});
  ASSERT_FALSE(at_midpoint.ok()) << at_midpoint->uv.transpose();
  EXPECT_NE(at_midpoint.status().message().find("print's contrast falls to"), std::string::npos)
      << at_midpoint.status().message();

  const Eigen::Vector2d centre(369.67755, 195.17644);
  const auto other = DetectInTestImage("edge_midpoint_centre_found.png", centre);
  ASSERT_TRUE(other.ok()) << other.status().message();
  EXPECT_LT((other->uv - centre).norm(), 0.15) << other->uv.transpose();
}

TEST(DetectFiducial, FindsNothingInImagesWithoutTheFiducial) {
  const CameraModel camera = testing::Pinhole();
  std::mt19937_64 rng(17);
  Eigen::Isometry3d behind = Eigen::Isometry3d::Identity();
  behind.translation() = Eigen::Vector3d(-5, 0, 0);
  for (int i = 0; i < 25; ++i) {
    RenderOptions o = RandomConditions(rng, {0.0, 0.0, 0.0});
    o.rocks = 30;
    o.terrain_contrast = 0.2;
    o.links_Rover = {BoxAlong({0.5, -0.2, -0.2}, {0.8, 0.05, 0.05}, 0.06, 0.05)};
    const auto image = RenderFiducial(camera, behind, o).value().image;
    const auto found = DetectFiducial(image, {});
    ASSERT_FALSE(found.ok()) << "image " << i << ": found at " << found->uv.transpose();
    EXPECT_EQ(found.status().code(), StatusCode::kNoSolution);
    EXPECT_EQ(found.status().message().rfind("fiducial not found: ", 0), 0u);
  }
}

TEST(DetectFiducial, RefusesAMostlyHiddenPlate) {
  const CameraModel camera = testing::Pinhole();
  const auto X = testing::PlateFacing({0.7, 0.0, 0.0}, -Eigen::Vector3d::UnitX(), 0.4);
  for (double angle : {0.0, 1.0, 2.5, 4.0}) {
    RenderOptions o;
    o.occlusion_fraction = 0.6;
    o.occlusion_angle = angle;
    const Trial t = RenderAndDetect(camera, X, o);
    EXPECT_FALSE(t.detection.ok())
        << "occluder at " << angle << ": found " << t.detection->uv.transpose();
  }
}

// Over-exposed white squares clip at full scale; the clipped pixels are left out of the fit and
// the centre comes from the rest, as accurately.
TEST(DetectFiducial, FindsTheCentreThroughClippedWhiteSquares) {
  const CameraModel camera = testing::Pinhole();
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> unit(0, 1);
  int detected = 0;
  for (int i = 0; i < 12; ++i) {
    RenderOptions o;
    o.seed = uint64_t(i + 1);
    o.bit_depth = i % 2 == 0 ? 8 : 12;
    o.exposure = 1.3 + 0.6 * unit(rng);  // white at 1.1-1.6 x full scale
    const Eigen::Vector3d p(0.7, 0.02 * (unit(rng) - 0.5), 0.02 * (unit(rng) - 0.5));
    const Trial t = RenderAndDetect(
        camera, testing::PlateFacing(p, -Eigen::Vector3d::UnitX(), 0.6 * unit(rng)), o);
    size_t clipped = 0;
    for (uint16_t v : t.rendering.image.pixels) clipped += v == t.rendering.image.FullScale();
    ASSERT_GT(clipped, 200u) << "image " << i << " is not over-exposed";
    if (!t.detection.ok()) continue;
    ++detected;
    EXPECT_LT(t.error(), 0.1) << "image " << i;
  }
  EXPECT_GE(detected, 11);
}

TEST(DetectFiducial, RefusesASaturatedImage) {
  const CameraModel camera = testing::Pinhole();
  RenderOptions o;
  o.exposure = 6;  // the white quadrants, and much of the black, at full scale
  const Trial t =
      RenderAndDetect(camera, testing::PlateFacing({0.7, 0, 0}, -Eigen::Vector3d::UnitX(), 0.4), o);
  ASSERT_FALSE(t.detection.ok());
  EXPECT_EQ(t.detection.status().code(), StatusCode::kNoSolution);
}

TEST(DetectFiducial, RefusesABadSearchWindow) {
  const GrayImage image(64, 64, 8);
  DetectOptions options;
  options.near = Eigen::Vector2d(30, 30);
  options.radius_px = 0;
  EXPECT_EQ(DetectFiducial(image, options).status().code(), StatusCode::kInvalidInput);
  options.radius_px = 10;
  options.near = Eigen::Vector2d(5000, 30);
  EXPECT_EQ(DetectFiducial(image, options).status().code(), StatusCode::kNoSolution);
}

}  // namespace
}  // namespace vgm
