// HIPS (the paper's Section 2.1): refits every CAHVORE parameter of each camera from the 5D
// samples (nominal-FK fiducial position <-> detected pixel) and uses them in T1.
#pragma once

#include "vgm/algorithms/algorithm.h"

namespace vgm {

class HipsAlgorithm : public VgmAlgorithm {
 public:
  std::string Name() const override { return "hips"; }
  Status FitModel(const NominalSystem& nominal, const std::vector<Sample>& train,
                  const FitOptions& options) override;
  ModelFiles StandardFiles() const override;
  const CameraModel& left() const { return models_.left; }
  const CameraModel& right() const { return models_.right; }

 protected:
  Eigen::Matrix3d ModelCovariance(const Proposal& proposal) const override;

 private:
  Eigen::MatrixXd covariance_left_, covariance_right_;  // of each camera's NumParams()
};

}  // namespace vgm
