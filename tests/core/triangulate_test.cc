#include "vgm/stereo/triangulate.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "test_models.h"
#include "vgm/camera/projection.h"

namespace vgm {
namespace {

TEST(Triangulate, RecoversPointsSeenByTheTestbedPair) {
  const CameraModel left = testing::TestbedLeft();
  const CameraModel right = testing::TestbedRight();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> x(0.7, 1.1), y(-0.3, 0.1), z(-0.1, 0.2);
  double worst = 0;
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d p(x(rng), y(rng), z(rng));
    const auto point = Triangulate(left, right, ProjectToPixel(left, p).value(),
                                   ProjectToPixel(right, p).value(), 0.1);
    ASSERT_TRUE(point.ok()) << point.status().message();
    worst = std::max(worst, (point->p_Rover - p).norm());
    EXPECT_LT(point->miss_distance, 1e-12);
  }
  EXPECT_LT(worst, 1e-10);
}

TEST(Triangulate, RecoversPointsThroughAMovingPupil) {
  // Two VW fisheyes 20 cm apart: the rays' origins differ from C by millimetres.
  const CameraModel left = testing::VwFisheye();
  CameraModel right = left;
  right.c += Eigen::Vector3d(0, 0.2, 0);
  const Eigen::Vector3d p = left.c + 0.8 * left.a + Eigen::Vector3d(0.1, 0.15, -0.2);
  const auto point = Triangulate(left, right, ProjectToPixel(left, p).value(),
                                 ProjectToPixel(right, p).value(), 0.0);
  ASSERT_TRUE(point.ok()) << point.status().message();
  EXPECT_LT((point->p_Rover - p).norm(), 1e-10);
  EXPECT_EQ(point->covariance, Eigen::Matrix3d::Zero());
}

TEST(Triangulate, CovarianceMatchesMonteCarlo) {
  const CameraModel left = testing::TestbedLeft();
  const CameraModel right = testing::TestbedRight();
  const Eigen::Vector3d p(0.9, -0.1, 0.05);
  const Eigen::Vector2d uvl = ProjectToPixel(left, p).value();
  const Eigen::Vector2d uvr = ProjectToPixel(right, p).value();
  const double sigma_px = 0.1;
  const auto nominal = Triangulate(left, right, uvl, uvr, sigma_px);
  ASSERT_TRUE(nominal.ok());
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, sigma_px);
  const int n = 20000;
  Eigen::Matrix3d sample = Eigen::Matrix3d::Zero();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d dl(noise(rng), noise(rng)), dr(noise(rng), noise(rng));
    const Eigen::Vector3d q = Triangulate(left, right, uvl + dl, uvr + dr, 0).value().p_Rover;
    sample += (q - p) * (q - p).transpose();
  }
  sample /= n;
  // Compare along the principal axes: the range axis dominates (~1 mm), the others ~0.1 mm.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(nominal->covariance);
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d axis = eig.eigenvectors().col(k);
    const double predicted = axis.dot(nominal->covariance * axis);
    const double measured = axis.dot(sample * axis);
    EXPECT_NEAR(measured / predicted, 1.0, 0.05) << "axis " << k;
  }
}

TEST(Triangulate, CovarianceMatchesFiniteDifferenceJacobian) {
  const CameraModel left = testing::TestbedLeft();
  const CameraModel right = testing::TestbedRight();
  const Eigen::Vector4d uv(300.2, 250.7, 240.1, 250.9);
  Eigen::Matrix<double, 3, 4> jacobian;
  for (int k = 0; k < 4; ++k) {
    Eigen::Vector4d plus = uv, minus = uv;
    plus[k] += 1e-4;
    minus[k] -= 1e-4;
    const auto tp = Triangulate(left, right, plus.head<2>(), plus.tail<2>(), 0).value();
    const auto tm = Triangulate(left, right, minus.head<2>(), minus.tail<2>(), 0).value();
    jacobian.col(k) = (tp.p_Rover - tm.p_Rover) / 2e-4;
  }
  const auto point = Triangulate(left, right, uv.head<2>(), uv.tail<2>(), 0.25);
  ASSERT_TRUE(point.ok());
  const Eigen::Matrix3d expected = 0.0625 * jacobian * jacobian.transpose();
  EXPECT_LE((point->covariance - expected).norm(), 1e-6 * expected.norm());
}

TEST(Triangulate, RefusesParallelRays) {
  const CameraModel left = testing::TestbedLeft();
  CameraModel right = left;
  right.c += Eigen::Vector3d(0, 0.1, 0);
  const Eigen::Vector2d uv(320, 240);
  const auto point = Triangulate(left, right, uv, uv, 0.1);
  ASSERT_FALSE(point.ok());
  EXPECT_EQ(point.status().code(), StatusCode::kNoSolution);
  EXPECT_NE(point.status().message().find("parallel"), std::string::npos);
}

TEST(Triangulate, RefusesRaysThatMeetBehindTheCameras) {
  // Negative disparity: the right camera looks left of the left camera's ray.
  const CameraModel left = testing::TestbedLeft();
  const CameraModel right = testing::TestbedRight();
  const auto point = Triangulate(left, right, {300, 240}, {340, 240}, 0.1);
  ASSERT_FALSE(point.ok());
  EXPECT_EQ(point.status().code(), StatusCode::kNoSolution);
  EXPECT_NE(point.status().message().find("behind"), std::string::npos);
}

TEST(Triangulate, RefusesABadSigma) {
  const CameraModel left = testing::TestbedLeft();
  const auto point = Triangulate(left, testing::TestbedRight(), {300, 240}, {260, 240}, -1);
  ASSERT_FALSE(point.ok());
  EXPECT_EQ(point.status().code(), StatusCode::kInvalidInput);
}

}  // namespace
}  // namespace vgm
