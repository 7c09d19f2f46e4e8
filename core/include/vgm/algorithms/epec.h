// EPEC (the paper's Section 2.2): a table of correction vectors CV = P_kin - P_vis, indexed by
// the visual position P_vis; a target's command is P_vis_tgt + CV of the nearest entry (T2).
#pragma once

#include <vector>

#include "vgm/algorithms/algorithm.h"

namespace vgm {

struct CorrectionVector {
  Eigen::Vector3d p_vis_Rover;  // the fiducial triangulated by the nominal cameras
  Eigen::Vector3d cv_Rover;     // P_kin - P_vis (m)
};

class EpecAlgorithm : public VgmAlgorithm {
 public:
  std::string Name() const override { return "epec"; }
  Status Fit(const NominalSystem& nominal, const std::vector<Sample>& train,
             const FitOptions& options) override;
  Status Save(const std::string& dir) const override;
  const std::vector<CorrectionVector>& table() const { return table_; }

 protected:
  Eigen::Vector3d Correction(const Eigen::Vector3d& p_target_Rover) const override;

 private:
  std::vector<CorrectionVector> table_;
};

}  // namespace vgm
