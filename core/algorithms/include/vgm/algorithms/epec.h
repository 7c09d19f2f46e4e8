// EPEC (the paper's Section 2.2): a table of correction vectors CV = P_kin - P_vis, indexed by
// the visual position P_vis; a target's command is P_vis_tgt + CV of the nearest entry (T2).
#pragma once

#include <optional>
#include <vector>

#include "vgm/algorithms/algorithm.h"
#include "vgm/stereo/correction_vector.h"

namespace vgm {

class EpecAlgorithm : public VgmAlgorithm {
 public:
  std::string Name() const override { return "epec"; }
  Status FitModel(const NominalSystem& nominal, const std::vector<Sample>& train,
                  const FitOptions& options) override;
  ModelFiles StandardFiles() const override;
  // Online EPEC (the paper's Section 2.2.2): the correction vectors measured at the target
  // (combined by their detection noise) replace the table lookup.
  StatusOr<Proposal> ProposeOnline(const Eigen::Vector2d& uv_left, const Eigen::Vector2d& uv_right,
                                   const std::vector<Sample>& online) const override;
  const std::vector<CorrectionVector>& table() const { return table_; }
  // Every training row's vector, kept in the table or not (report().downweighted).
  const std::vector<CorrectionVector>& measured() const { return measured_; }

 protected:
  Eigen::Vector3d Correction(const Eigen::Vector3d& p_target_Rover) const override;
  // The noise of the correction vector used: the nearest entry's (or the online one's).
  Eigen::Matrix3d ModelCovariance(const Proposal& proposal) const override;
  const CorrectionVector* Nearest(const Eigen::Vector3d& p_Rover) const;

 private:
  std::optional<CorrectionVector> online_cv_;  // set only inside ProposeOnline's copy
  std::vector<CorrectionVector> table_;
  std::vector<CorrectionVector> measured_;
};

}  // namespace vgm
