#include "vgm/stereo/predicted_fiducial.h"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "vgm/camera/projection.h"

namespace vgm {

StatusOr<PredictedFiducial> PredictFiducial(const CameraModel& left, const CameraModel& right,
                                            const Eigen::Vector3d& p_Rover,
                                            const Eigen::Matrix3d& covariance_m2) {
  PredictedFiducial out;
  out.p_Rover = p_Rover;
  out.covariance_m2 = covariance_m2;
  const CameraModel* models[2] = {&left, &right};
  ImagePrediction* images[2] = {&out.left, &out.right};
  for (int k = 0; k < 2; ++k) {
    auto projected = ProjectWithJacobians(*models[k], p_Rover);
    if (!projected.ok()) {
      return projected.status().WithContext(k == 0 ? "predicted fiducial in the left camera"
                                                   : "predicted fiducial in the right camera");
    }
    images[k]->uv = projected->uv;
    images[k]->covariance_px2 = projected->duv_dp * covariance_m2 * projected->duv_dp.transpose();
  }
  return out;
}

Ellipse EllipseOf(const Eigen::Matrix2d& covariance_px2) {
  const Eigen::Matrix2d symmetric = 0.5 * (covariance_px2 + covariance_px2.transpose());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(symmetric);
  const Eigen::Vector2d values = solver.eigenvalues().cwiseMax(0.0);  // ascending
  const Eigen::Vector2d major = solver.eigenvectors().col(1);
  return {std::sqrt(values[1]), std::sqrt(values[0]), std::atan2(major.y(), major.x())};
}

}  // namespace vgm
