// HIPS (the paper's Section 2.1): refits every CAHVORE parameter of each camera from the 5D
// samples (nominal-FK fiducial position <-> detected pixel) and uses them in T1.
#pragma once

#include "vgm/algorithms/algorithm.h"

namespace vgm {

class HipsAlgorithm : public VgmAlgorithm {
 public:
  std::string Name() const override { return "hips"; }
  Status Fit(const NominalSystem& nominal, const std::vector<Sample>& train,
             const FitOptions& options) override;
  Status Save(const std::string& dir) const override;
  const CameraModel& left() const { return models_.left; }
  const CameraModel& right() const { return models_.right; }

 protected:
  Eigen::Matrix3d ModelCovariance(const Proposal& proposal) const override;

 private:
  Eigen::MatrixXd covariance_left_, covariance_right_;  // of each camera's NumParams()
};

// The workspace covariance a pair of cameras' parameter covariances give the point triangulated
// from uv (first order, central differences). Shared by HIPS and joint.
Eigen::Matrix3d TriangulationModelCovariance(const CameraModel& left, const CameraModel& right,
                                             const Eigen::MatrixXd& covariance_left,
                                             const Eigen::MatrixXd& covariance_right,
                                             const Eigen::Vector2d& uv_left,
                                             const Eigen::Vector2d& uv_right);

}  // namespace vgm
