// The flight standard: nominal cameras (T1), no correction (T2), nominal arm (T3).
#pragma once

#include "vgm/algorithms/algorithm.h"

namespace vgm {

class FlightAlgorithm : public VgmAlgorithm {
 public:
  std::string Name() const override { return "flight"; }
  Status FitModel(const NominalSystem& nominal, const std::vector<Sample>& train,
                  const FitOptions& options) override;
  ModelFiles StandardFiles() const override;
  // The flight standard learns nothing online.
  StatusOr<Proposal> ProposeOnline(const Eigen::Vector2d& uv_left, const Eigen::Vector2d& uv_right,
                                   const std::vector<Sample>& /*online*/) const override {
    return Propose(uv_left, uv_right);
  }

 protected:
  // The visual-kinematic mismatch the training samples show (isotropic).
  Eigen::Matrix3d ModelCovariance(const Proposal& proposal) const override;

 private:
  double mismatch_m_ = 0;  // RMS |P_kin - P_vis| over the training samples
};

}  // namespace vgm
