// The flight standard: nominal cameras (T1), no correction (T2), nominal arm (T3).
#pragma once

#include "vgm/algorithms/algorithm.h"

namespace vgm {

class FlightAlgorithm : public VgmAlgorithm {
 public:
  std::string Name() const override { return "flight"; }
  Status Fit(const NominalSystem& nominal, const std::vector<Sample>& train,
             const FitOptions& options) override;
  Status Save(const std::string& dir) const override;
  // The flight standard learns nothing online.
  StatusOr<Proposal> ProposeOnline(const Eigen::Vector2d& uv_left, const Eigen::Vector2d& uv_right,
                                   const std::vector<Sample>& /*online*/) const override {
    return Propose(uv_left, uv_right);
  }
};

}  // namespace vgm
