// DHTune (the paper's Section 2.3): refits the arm's DH model (joint offsets, a, d, alpha and
// the base position) so that the fiducial, through the nominal cameras, lands on its detected
// pixels; the refit arm is used in T3.
#pragma once

#include "vgm/algorithms/algorithm.h"

namespace vgm {

class DhTuneAlgorithm : public VgmAlgorithm {
 public:
  std::string Name() const override { return "dhtune"; }
  Status FitModel(const NominalSystem& nominal, const std::vector<Sample>& train,
                  const FitOptions& options) override;
  ModelFiles StandardFiles() const override;
  const ArmModel& arm() const { return models_.arm; }

 protected:
  Eigen::Matrix3d ModelCovariance(const Proposal& proposal) const override;

 private:
  Eigen::MatrixXd covariance_;  // of the arm parameters (dh_template.h layout)
};

}  // namespace vgm
