// auto (vgm's own): picks the algorithm for a data set by leave-one-out cross-validation on the
// training samples. Each candidate is fit without sample i and proposes for sample i's pixels;
// its score is the paper's workspace residual ||FK_nom(q) - FK_nom(q_i)|| averaged over i, with
// its standard error (reported, so planners see which differences are noise). The lowest
// residual is chosen; the chosen candidate, fit on every sample, then does the work.
#pragma once

#include <memory>

#include "vgm/algorithms/algorithm.h"

namespace vgm {

class AutoAlgorithm : public VgmAlgorithm {
 public:
  std::string Name() const override { return "auto"; }
  Status FitModel(const NominalSystem& nominal, const std::vector<Sample>& train,
                  const FitOptions& options) override;
  ModelFiles StandardFiles() const override;
  StatusOr<Proposal> Propose(const Eigen::Vector2d& uv_left,
                             const Eigen::Vector2d& uv_right) const override {
    return chosen_->Propose(uv_left, uv_right);
  }
  StatusOr<Proposal> ProposeOnline(const Eigen::Vector2d& uv_left, const Eigen::Vector2d& uv_right,
                                   const std::vector<Sample>& online) const override;
  const std::string& chosen() const { return report_.algorithm; }
  StatusOr<Eigen::Vector3d> CommandPoint(const Eigen::Vector2d& uv_left,
                                         const Eigen::Vector2d& uv_right) const override {
    return chosen_->CommandPoint(uv_left, uv_right);
  }
  Eigen::Vector3d ModelToolPosition(const Eigen::VectorXd& q) const override {
    return chosen_->ModelToolPosition(q);
  }
  Eigen::VectorXd LinkAngles(const Sample& sample) const override {
    return chosen_->LinkAngles(sample);
  }

 protected:
  bool CalibratesPrediction() const override { return false; }  // the chosen one calibrates

 private:
  std::unique_ptr<VgmAlgorithm> chosen_;
};

}  // namespace vgm
