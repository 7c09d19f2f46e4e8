// epec-interp (vgm's own): EPEC's correction vectors interpolated smoothly instead of taken from
// the nearest entry. The field CV(P_vis) is modelled as an affine trend plus a Gaussian-kernel
// ridge regression of what the trend leaves; the kernel's length scale and the ridge are chosen
// by leave-one-out cross-validation over a fixed grid scaled to the data's spread, so nothing is
// tuned to one data set.
#pragma once

#include "vgm/algorithms/epec.h"

namespace vgm {

class EpecInterpAlgorithm : public EpecAlgorithm {
 public:
  std::string Name() const override { return "epec-interp"; }
  Status FitModel(const NominalSystem& nominal, const std::vector<Sample>& train,
                  const FitOptions& options) override;
  double length_scale() const { return length_scale_; }
  double ridge() const { return ridge_; }

 protected:
  Eigen::Vector3d Correction(const Eigen::Vector3d& p_target_Rover) const override;

 private:
  Eigen::Vector3d centre_ = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 3, 4> trend_ = Eigen::Matrix<double, 3, 4>::Zero();  // [B | a]
  Eigen::MatrixX3d weights_;  // kernel weights per training point
  double length_scale_ = 0;
  double ridge_ = 0;
};

}  // namespace vgm
