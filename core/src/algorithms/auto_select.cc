#include "vgm/algorithms/auto_select.h"

#include <limits>

namespace vgm {

Status AutoAlgorithm::Fit(const NominalSystem& nominal, const std::vector<Sample>& train,
                          const FitOptions& options) {
  SetTrainingPoses(nominal, train, options);
  const DhChain chain(nominal.arm);
  std::map<std::string, double> scores;
  std::string best_name = "flight";
  double best = std::numeric_limits<double>::infinity();
  if (train.size() >= 2) {
    for (const std::string& name : CandidateAlgorithms()) {
      double sum = 0;
      int count = 0;
      for (size_t i = 0; i < train.size(); ++i) {
        std::vector<Sample> rest;
        FitOptions rest_options = options;
        rest_options.weights.clear();
        for (size_t k = 0; k < train.size(); ++k) {
          if (k == i) continue;
          rest.push_back(train[k]);
          if (k < options.weights.size()) rest_options.weights.push_back(options.weights[k]);
        }
        VGM_ASSIGN_OR_RETURN(std::unique_ptr<VgmAlgorithm> candidate, MakeAlgorithm(name));
        VGM_RETURN_IF_ERROR(candidate->Fit(nominal, rest, rest_options));
        auto proposal = candidate->Propose(train[i].uv_left, train[i].uv_right);
        // A held-out sample the candidate cannot reach counts against it, at 1 m.
        sum +=
            proposal.ok()
                ? 1000 * (chain.ToolPosition(proposal->q) - chain.ToolPosition(train[i].q)).norm()
                : 1000.0;
        ++count;
      }
      scores[name] = sum / count;
      if (scores[name] < best) {
        best = scores[name];
        best_name = name;
      }
    }
  }
  VGM_ASSIGN_OR_RETURN(chosen_, MakeAlgorithm(best_name));
  VGM_RETURN_IF_ERROR(chosen_->Fit(nominal, train, options));
  models_ = nominal;
  report_ = chosen_->report();
  report_.selected_by = "auto";
  report_.cross_validated_mm = scores;
  return Status::Ok();
}

Status AutoAlgorithm::Save(const std::string& dir) const {
  VGM_RETURN_IF_ERROR(chosen_->Save(dir));
  return SaveReport(dir);  // the chosen algorithm's report, with the cross-validation added
}

StatusOr<Proposal> AutoAlgorithm::ProposeOnline(const Eigen::Vector2d& uv_left,
                                                const Eigen::Vector2d& uv_right,
                                                const std::vector<Sample>& online) const {
  return chosen_->ProposeOnline(uv_left, uv_right, online);
}

}  // namespace vgm
