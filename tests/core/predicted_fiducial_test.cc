#include "vgm/stereo/predicted_fiducial.h"

#include <gtest/gtest.h>

#include <cmath>

#include "test_models.h"
#include "vgm/algorithms/algorithm.h"
#include "vgm/camera/projection.h"

namespace vgm {
namespace {

// duv_dp by central differences of the projection itself, independent of the AD Jacobian.
Eigen::Matrix<double, 2, 3> NumericJacobian(const CameraModel& model, const Eigen::Vector3d& p) {
  Eigen::Matrix<double, 2, 3> j;
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    d[k] = h;
    j.col(k) =
        (ProjectToPixel(model, p + d).value() - ProjectToPixel(model, p - d).value()) / (2 * h);
  }
  return j;
}

TEST(PredictFiducial, CarriesTheCovarianceThroughEachCamera) {
  for (const CameraModel& left : {testing::TestbedLeft(), testing::VwFisheye()}) {
    CameraModel right = left;
    right.c += Eigen::Vector3d(0, 0.2, 0);
    const Eigen::Vector3d p = left.c + 0.9 * left.a + Eigen::Vector3d(0.05, 0.02, -0.03);
    Eigen::Matrix3d c;
    c << 4, 1, 0.5, 1, 2, -0.3, 0.5, -0.3, 1;
    c *= 1e-6;  // mm-sized
    const auto predicted = PredictFiducial(left, right, p, c);
    ASSERT_TRUE(predicted.ok()) << predicted.status().message();
    EXPECT_LT((predicted->left.uv - ProjectToPixel(left, p).value()).norm(), 1e-9);
    EXPECT_LT((predicted->right.uv - ProjectToPixel(right, p).value()).norm(), 1e-9);
    const std::pair<const CameraModel*, const ImagePrediction*> cameras[] = {
        {&left, &predicted->left}, {&right, &predicted->right}};
    for (const auto& [model, image] : cameras) {
      const Eigen::Matrix<double, 2, 3> j = NumericJacobian(*model, p);
      const Eigen::Matrix2d expected = j * c * j.transpose();
      EXPECT_LT((image->covariance_px2 - expected).norm(), 1e-5 * expected.norm());
    }
  }
}

TEST(PredictFiducial, RefusesAPointBehindACamera) {
  const CameraModel left = testing::TestbedLeft();
  const Eigen::Vector3d behind = left.c - 0.5 * left.a;
  EXPECT_FALSE(
      PredictFiducial(left, testing::TestbedRight(), behind, Eigen::Matrix3d::Identity()).ok());
}

TEST(EllipseOf, FindsTheAxesOfARotatedCovariance) {
  const double angle = 0.5;
  Eigen::Matrix2d r;
  r << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
  const Eigen::Matrix2d c = r * Eigen::Vector2d(9, 4).asDiagonal() * r.transpose();
  const Ellipse e = EllipseOf(c);
  EXPECT_NEAR(e.major_px, 3, 1e-12);
  EXPECT_NEAR(e.minor_px, 2, 1e-12);
  // The axis is a line: angle and angle + pi are the same ellipse.
  EXPECT_NEAR(std::remainder(e.angle - angle, M_PI), 0, 1e-12);
}

TEST(ProposalPrediction, IsTheTargetWithThePredictedResidualAsItsSpread) {
  const auto nominal = ReadNominalSystem(testing::SourcePath("data/testbed"));
  ASSERT_TRUE(nominal.ok()) << nominal.status().message();
  auto flight = MakeAlgorithm("flight");
  ASSERT_TRUE(flight.ok());
  ASSERT_TRUE((*flight)->Fit(*nominal, {}, FitOptions{}).ok());
  const Eigen::Vector3d p_rock_Rover(0.84, -0.13, 0.04);
  const Eigen::Vector2d uv_left = ProjectToPixel(nominal->left, p_rock_Rover).value();
  const Eigen::Vector2d uv_right = ProjectToPixel(nominal->right, p_rock_Rover).value();
  const auto proposal = (*flight)->Propose(uv_left, uv_right);
  ASSERT_TRUE(proposal.ok()) << proposal.status().message();
  ASSERT_TRUE(proposal->predicted.has_value());
  // The nominal arm reaches the point exactly, so the fiducial is expected on the target.
  EXPECT_LT((proposal->predicted->left.uv - uv_left).norm(), 1e-3);
  EXPECT_LT((proposal->predicted->right.uv - uv_right).norm(), 1e-3);
  EXPECT_NEAR(1000 * std::sqrt(proposal->predicted->covariance_m2.trace()),
              proposal->predicted_residual_mm, 1e-9);
  EXPECT_GT(proposal->predicted->left.covariance_px2.trace(), 0);
}

}  // namespace
}  // namespace vgm
