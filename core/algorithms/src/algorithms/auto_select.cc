#include "vgm/algorithms/auto_select.h"

#include <cmath>

namespace vgm {

Status AutoAlgorithm::FitModel(const NominalSystem& nominal, const std::vector<Sample>& train,
                               const FitOptions& options) {
  SetTrainingPoses(nominal, train, options);
  std::map<std::string, double> means, standard_errors;
  std::string chosen = "flight";
  if (train.size() >= 2) {
    for (const std::string& name : CandidateAlgorithms()) {
      std::vector<double> residuals;
      for (size_t i = 0; i < train.size(); ++i) {
        std::vector<Sample> rest;
        FitOptions rest_options = options;
        rest_options.weights.clear();
        rest_options.prediction_folds = 0;  // only the chosen one's predictions are used
        for (size_t k = 0; k < train.size(); ++k) {
          if (k == i) continue;
          rest.push_back(train[k]);
          if (k < options.weights.size()) rest_options.weights.push_back(options.weights[k]);
        }
        VGM_ASSIGN_OR_RETURN(std::unique_ptr<VgmAlgorithm> candidate, MakeAlgorithm(name));
        VGM_RETURN_IF_ERROR(candidate->Fit(nominal, rest, rest_options));
        // The held-out miss as CalibratePrediction measures it: where the candidate would send
        // the fiducial for the row's pixels less where its arm model puts it at the row's
        // joints (comparing two redundant IK configurations through the nominal arm instead
        // measured the nominal arm's error as much as the candidate's). A row the candidate
        // cannot triangulate counts against it, at 1 m.
        const auto command = candidate->CommandPoint(train[i].uv_left, train[i].uv_right);
        residuals.push_back(command.ok() ? 1000 * (*command - candidate->ModelToolPosition(
                                                                  candidate->LinkAngles(train[i])))
                                                      .norm()
                                         : 1000.0);
      }
      const double n = static_cast<double>(residuals.size());
      double mean = 0, ss = 0;
      for (double r : residuals) mean += r / n;
      for (double r : residuals) ss += (r - mean) * (r - mean);
      means[name] = mean;
      standard_errors[name] = std::sqrt(ss / (n - 1) / n);
    }
    // The lowest cross-validated residual. (The one-standard-error rule, the simplest candidate
    // within one SE of the best, was measured too: it matched the test set's best no more often
    // and chose worse with every error source on, where the choice matters.)
    for (const auto& [name, mean] : means) {
      if (mean < means[chosen]) chosen = name;
    }
  }
  VGM_ASSIGN_OR_RETURN(chosen_, MakeAlgorithm(chosen));
  VGM_RETURN_IF_ERROR(chosen_->Fit(nominal, train, options));
  models_ = nominal;
  report_ = chosen_->report();
  report_.selected_by = "auto";
  report_.cross_validated_mm = means;
  report_.cross_validated_se_mm = standard_errors;
  return Status::Ok();
}

// Files() adds auto's fit.json: the chosen algorithm's report with the cross-validation added.
ModelFiles AutoAlgorithm::StandardFiles() const { return chosen_->StandardFiles(); }

StatusOr<Proposal> AutoAlgorithm::ProposeOnline(const Eigen::Vector2d& uv_left,
                                                const Eigen::Vector2d& uv_right,
                                                const std::vector<Sample>& online) const {
  return chosen_->ProposeOnline(uv_left, uv_right, online);
}

}  // namespace vgm
