#include "vgm/camera/projection.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

#include "cmod_reference.h"
#include "test_models.h"

namespace vgm {
namespace {

using testing::RefProject;
using testing::RefUnproject;

struct Case {
  const char* name;
  CameraModel model;
  double pixel_margin;  // pixels this far inside the image edge are tested
};

std::vector<Case> AllModels() {
  return {
      {"testbed_general", testing::TestbedLeft(), 0.0},
      {"vw_general", testing::VwFisheye(CahvoreType::kGeneral), 0.0},
      {"vw_fisheye", testing::VwFisheye(CahvoreType::kFisheye), 0.0},
      {"vw_perspective", testing::VwFisheye(CahvoreType::kPerspective), 200.0},
      {"testbed_cahvor", testing::TestbedCahvor(), 0.0},
      {"testbed_cahv", testing::TestbedCahv(), 0.0},
  };
}

// Rover-frame points seen by the model: the reference ray of a random pixel, at a random range
// from 5 cm (inside the pupil's motion for the fisheye) to 30 m.
std::vector<Eigen::Vector3d> PointsInView(const Case& c, int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.5 + c.pixel_margin,
                                           c.model.width - 0.5 - c.pixel_margin);
  std::uniform_real_distribution<double> v(-0.5 + c.pixel_margin,
                                           c.model.height - 0.5 - c.pixel_margin);
  std::uniform_real_distribution<double> log_range(std::log(0.05), std::log(30.0));
  std::vector<Eigen::Vector3d> points;
  while (static_cast<int>(points.size()) < count) {
    const auto ray = RefUnproject(c.model, {u(rng), v(rng)});
    if (!ray) continue;
    const double range = std::exp(log_range(rng));
    const testing::V3 p = ray->origin + static_cast<testing::Real>(range) * ray->direction;
    points.emplace_back(static_cast<double>(p.x), static_cast<double>(p.y),
                        static_cast<double>(p.z));
  }
  return points;
}

TEST(CahvoreProject, MatchesCmodOnEveryModelType) {
  for (const Case& c : AllModels()) {
    SCOPED_TRACE(c.name);
    double worst = 0;
    for (const Eigen::Vector3d& p : PointsInView(c, 2000, 1)) {
      const auto ref = RefProject(c.model, p);
      ASSERT_TRUE(ref.has_value());
      const auto uv = ProjectToPixel(c.model, p);
      ASSERT_TRUE(uv.ok()) << uv.status().message();
      worst = std::max(worst, std::hypot(uv->x() - static_cast<double>(ref->u),
                                         uv->y() - static_cast<double>(ref->v)));
    }
    EXPECT_LE(worst, 1e-6) << "worst projection difference from cmod (px)";
  }
}

// ProjectToPixels runs CAHVORE four points at a time; each result must be the one-point one, to
// the bit, and each refusal the same refusal: points in view, behind, on the axis, at the
// centre, far off to the side, and a count that leaves a tail.
TEST(ProjectToPixels, EqualsOnePointAtATimeBitForBit) {
  std::vector<Case> cases = AllModels();
  Case sine = cases[1];
  sine.name = "vw_general_negative_linearity";
  sine.model.linearity = -0.4;
  cases.push_back(sine);
  Case still = cases[1];
  still.name = "vw_general_without_pupil_motion";
  still.model.e.setZero();
  cases.push_back(still);
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    std::vector<Eigen::Vector3d> points = PointsInView(c, 4001, 7);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> box(-3.0, 3.0);
    for (int i = 0; i < 2000; ++i) {
      points.push_back(c.model.c + Eigen::Vector3d(box(rng), box(rng), box(rng)));
    }
    const Eigen::Vector3d axis = c.model.kind == CameraModelKind::kCahv ? c.model.a : c.model.o;
    for (double t : {-1.0, 0.0, 1e-9, 0.5, 2.0}) points.push_back(c.model.c + t * axis);
    Eigen::Matrix3Xd p_Rover(3, static_cast<Eigen::Index>(points.size()));
    for (size_t i = 0; i < points.size(); ++i)
      p_Rover.col(static_cast<Eigen::Index>(i)) = points[i];
    Eigen::Matrix2Xd uv;
    std::vector<CameraResult> results;
    const int failures = ProjectToPixels(c.model, p_Rover, &uv, &results);
    double params[kMaxCameraParams];
    c.model.ToParams(params);
    int refused = 0, differ = 0;
    for (size_t i = 0; i < points.size(); ++i) {
      Eigen::Vector2d one;
      const CameraResult result =
          ProjectToPixel(c.model.kind, params, points[i].data(), one.data());
      refused += result != CameraResult::kOk;
      ASSERT_EQ(results[i], result) << "point " << i;
      if (result == CameraResult::kOk) {
        differ += uv.col(static_cast<Eigen::Index>(i)) != one;
      }
    }
    EXPECT_EQ(differ, 0) << "projections not bit for bit the one-point ones";
    EXPECT_EQ(failures, refused);
    EXPECT_GT(refused, 0);  // the off-nominal points did reach the refusals
  }
}

TEST(CahvoreProject, MatchesCmodNearTheFisheyeEdgeAndCloseToTheCamera) {
  // The edges and corners of the VW fisheye's 1024 x 1024 image (beyond 90 deg from the axis
  // for the type-2 model) at 10 cm to 1 m. There the pupil has moved by up to 1.5 cm; closer
  // than a few times that, several (pupil, angle) pairs pass through one point and the
  // projection is not unique (cmod's Newton root, which vgm follows, is one of them).
  for (CahvoreType type : {CahvoreType::kFisheye, CahvoreType::kGeneral}) {
    const CameraModel model = testing::VwFisheye(type);
    double worst = 0;
    int tested = 0;
    for (double u : {-0.5, 1023.4}) {
      for (double v : {-0.5, 511.5, 1023.4}) {
        for (double range : {0.1, 0.3, 1.0}) {
          const auto ray = RefUnproject(model, {u, v});
          ASSERT_TRUE(ray.has_value());
          const testing::V3 p = ray->origin + static_cast<testing::Real>(range) * ray->direction;
          const Eigen::Vector3d point(static_cast<double>(p.x), static_cast<double>(p.y),
                                      static_cast<double>(p.z));
          const auto ref = RefProject(model, point);
          ASSERT_TRUE(ref.has_value());
          const auto uv = ProjectToPixel(model, point);
          ASSERT_TRUE(uv.ok()) << uv.status().message();
          worst = std::max(worst, std::hypot(uv->x() - static_cast<double>(ref->u),
                                             uv->y() - static_cast<double>(ref->v)));
          EXPECT_NEAR(uv->x(), u, 1e-6);
          EXPECT_NEAR(uv->y(), v, 1e-6);
          ++tested;
        }
      }
    }
    EXPECT_EQ(tested, 18);
    EXPECT_LE(worst, 1e-6);
  }
}

TEST(CahvoreUnproject, MatchesCmodRayDirectionAndOrigin) {
  for (const Case& c : AllModels()) {
    SCOPED_TRACE(c.name);
    std::mt19937 rng(2);
    std::uniform_real_distribution<double> u(-0.5 + c.pixel_margin,
                                             c.model.width - 0.5 - c.pixel_margin);
    std::uniform_real_distribution<double> v(-0.5 + c.pixel_margin,
                                             c.model.height - 0.5 - c.pixel_margin);
    double worst_angle = 0, worst_origin = 0;
    for (int i = 0; i < 2000; ++i) {
      const Eigen::Vector2d uv(u(rng), v(rng));
      const auto ref = RefUnproject(c.model, uv);
      ASSERT_TRUE(ref.has_value());
      const auto ray = PixelToRay(c.model, uv);
      ASSERT_TRUE(ray.ok()) << ray.status().message();
      const Eigen::Vector3d dir(static_cast<double>(ref->direction.x),
                                static_cast<double>(ref->direction.y),
                                static_cast<double>(ref->direction.z));
      const Eigen::Vector3d origin(static_cast<double>(ref->origin.x),
                                   static_cast<double>(ref->origin.y),
                                   static_cast<double>(ref->origin.z));
      EXPECT_NEAR(ray->direction_Rover.norm(), 1.0, 1e-15);
      worst_angle = std::max(worst_angle, std::atan2(ray->direction_Rover.cross(dir).norm(),
                                                     ray->direction_Rover.dot(dir)));
      worst_origin = std::max(worst_origin, (ray->origin_Rover - origin).norm());
    }
    EXPECT_LE(worst_angle, 1e-9) << "worst ray angle from cmod (rad)";
    EXPECT_LE(worst_origin, 1e-9) << "worst ray origin from cmod (m)";
  }
}

TEST(CahvoreLaws, ProjectOfUnprojectIsIdentity) {
  for (const Case& c : AllModels()) {
    SCOPED_TRACE(c.name);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-0.5 + c.pixel_margin,
                                             c.model.width - 0.5 - c.pixel_margin);
    std::uniform_real_distribution<double> v(-0.5 + c.pixel_margin,
                                             c.model.height - 0.5 - c.pixel_margin);
    double worst = 0;
    for (int i = 0; i < 1000; ++i) {
      const Eigen::Vector2d uv(u(rng), v(rng));
      const auto ray = PixelToRay(c.model, uv);
      ASSERT_TRUE(ray.ok());
      for (double range : {0.1, 1.0, 100.0}) {
        const auto again =
            ProjectToPixel(c.model, ray->origin_Rover + range * ray->direction_Rover);
        ASSERT_TRUE(again.ok()) << again.status().message();
        worst = std::max(worst, (*again - uv).norm());
      }
    }
    EXPECT_LE(worst, 1e-8);
  }
}

TEST(CahvoreLaws, UnprojectOfProjectContainsThePoint) {
  for (const Case& c : AllModels()) {
    SCOPED_TRACE(c.name);
    double worst = 0;
    for (const Eigen::Vector3d& p : PointsInView(c, 1000, 4)) {
      const auto uv = ProjectToPixel(c.model, p);
      ASSERT_TRUE(uv.ok());
      const auto ray = PixelToRay(c.model, *uv);
      ASSERT_TRUE(ray.ok());
      const Eigen::Vector3d to_point = p - ray->origin_Rover;
      // Angle between the ray and the direction from its origin to the point.
      worst = std::max(worst, std::atan2(to_point.cross(ray->direction_Rover).norm(),
                                         to_point.dot(ray->direction_Rover)));
    }
    EXPECT_LE(worst, 1e-9);
  }
}

TEST(CahvoreProject, VisionWorkbenchForwardReverse) {
  // The published check: pixels 100..900 out to 30 m and back (VW allows 3e-2 px). VW steps
  // from C; vgm's ray starts at the moved entrance pupil, so the trip closes to rounding.
  const CameraModel model = testing::VwFisheye();
  double worst = 0;
  for (int i = 100; i < 901; i += 100) {
    for (int j = 100; j < 901; j += 100) {
      const Eigen::Vector2d pixel(i, j);
      const auto ray = PixelToRay(model, pixel);
      ASSERT_TRUE(ray.ok());
      const auto uv = ProjectToPixel(model, ray->origin_Rover + 30 * ray->direction_Rover);
      ASSERT_TRUE(uv.ok());
      worst = std::max(worst, (*uv - pixel).norm());
    }
  }
  EXPECT_LT(worst, 1e-8);
}

TEST(CahvoreProject, RefusesPointsItCannotProjectWithAReason) {
  const CameraModel perspective = testing::TestbedLeft();
  // Straight behind: CAHV and CAHVOR (behind the image plane), a CAHVORE perspective
  // (theta * linearity >= pi/2) and the general testbed camera (theta = pi: no direction).
  for (const CameraModel& model : {perspective, testing::TestbedCahvor(), testing::TestbedCahv(),
                                   testing::VwFisheye(CahvoreType::kPerspective)}) {
    SCOPED_TRACE(KindName(model));
    const auto uv = ProjectToPixel(model, model.c - 1.0 * model.a);
    ASSERT_FALSE(uv.ok());
    EXPECT_EQ(uv.status().code(), StatusCode::kNoSolution);
    EXPECT_NE(uv.status().message().find("cannot be projected"), std::string::npos);
  }
  // The camera centre itself.
  const auto centre = ProjectToPixel(perspective, perspective.c);
  ASSERT_FALSE(centre.ok());
  EXPECT_EQ(centre.status().code(), StatusCode::kNoSolution);
}

TEST(CahvoreProject, PerspectiveLinearityRefusesAngleAtNinetyDegrees) {
  const CameraModel model = testing::VwFisheye(CahvoreType::kPerspective);
  // 90.5 deg from the optical axis: tan(theta) has no value there.
  const double angle = 90.5 * M_PI / 180.0;
  const Eigen::Vector3d p =
      model.c + std::cos(angle) * model.o + std::sin(angle) * model.o.unitOrthogonal();
  const auto uv = ProjectToPixel(model, p);
  ASSERT_FALSE(uv.ok());
  EXPECT_EQ(uv.status().code(), StatusCode::kNoSolution);
}

// ---- Derivatives against central finite differences ------------------------------------------

TEST(CahvoreJacobian, PointDerivativesMatchFiniteDifferences) {
  for (const Case& c : AllModels()) {
    SCOPED_TRACE(c.name);
    for (const Eigen::Vector3d& p : PointsInView(c, 50, 5)) {
      const auto jac = ProjectWithJacobians(c.model, p);
      ASSERT_TRUE(jac.ok());
      const double step = 1e-6 * std::max(1.0, (p - c.model.c).norm());
      for (int k = 0; k < 3; ++k) {
        Eigen::Vector3d plus = p, minus = p;
        plus[k] += step;
        minus[k] -= step;
        const Eigen::Vector2d fd =
            (ProjectToPixel(c.model, plus).value() - ProjectToPixel(c.model, minus).value()) /
            (2 * step);
        const double scale = std::max(1.0, jac->duv_dp.col(k).norm());
        EXPECT_LE((jac->duv_dp.col(k) - fd).norm(), 1e-5 * scale) << "d uv / d p" << k;
      }
    }
  }
}

TEST(CahvoreJacobian, ParameterDerivativesMatchFiniteDifferences) {
  for (const Case& c : AllModels()) {
    SCOPED_TRACE(c.name);
    const int n = c.model.NumParams();
    for (const Eigen::Vector3d& p : PointsInView(c, 20, 6)) {
      const auto jac = ProjectWithJacobians(c.model, p);
      ASSERT_TRUE(jac.ok());
      ASSERT_EQ(jac->duv_dparams.cols(), n);
      EXPECT_LE((jac->uv - ProjectToPixel(c.model, p).value()).norm(), 1e-9);
      double params[kMaxCameraParams];
      c.model.ToParams(params);
      for (int k = 0; k < n; ++k) {
        const double step = 1e-6 * std::max(1.0, std::abs(params[k]));
        CameraModel plus = c.model, minus = c.model;
        double pp[kMaxCameraParams], pm[kMaxCameraParams];
        std::copy(params, params + kMaxCameraParams, pp);
        std::copy(params, params + kMaxCameraParams, pm);
        pp[k] += step;
        pm[k] -= step;
        plus.SetParams(pp);
        minus.SetParams(pm);
        const Eigen::Vector2d fd =
            (ProjectToPixel(plus, p).value() - ProjectToPixel(minus, p).value()) / (2 * step);
        const double scale = std::max(1.0, jac->duv_dparams.col(k).norm());
        EXPECT_LE((jac->duv_dparams.col(k) - fd).norm(), 2e-5 * scale) << "d uv / d param " << k;
      }
    }
  }
}

TEST(CahvoreJacobian, RayDerivativesMatchFiniteDifferences) {
  for (const Case& c : AllModels()) {
    SCOPED_TRACE(c.name);
    const Eigen::Vector2d uv(0.3 * c.model.width, 0.7 * c.model.height);
    const auto jac = PixelToRayWithJacobians(c.model, uv);
    ASSERT_TRUE(jac.ok());
    for (int k = 0; k < 2; ++k) {
      Eigen::Vector2d plus = uv, minus = uv;
      plus[k] += 1e-4;
      minus[k] -= 1e-4;
      const Ray rp = PixelToRay(c.model, plus).value();
      const Ray rm = PixelToRay(c.model, minus).value();
      EXPECT_LE(
          (jac->ddirection_duv.col(k) - (rp.direction_Rover - rm.direction_Rover) / 2e-4).norm(),
          1e-9);
      EXPECT_LE((jac->dorigin_duv.col(k) - (rp.origin_Rover - rm.origin_Rover) / 2e-4).norm(),
                1e-9);
    }
  }
}

}  // namespace
}  // namespace vgm
