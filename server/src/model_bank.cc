#include "vgm/server/model_bank.h"

#include <set>

namespace vgm {

ModelBank::ModelBank(ObservationRepository* observations, ModelRepository* models,
                     PlanRepository* plans, NominalSystem nominal,
                     std::vector<std::string> algorithms, FitOptions fit)
    : observations_(observations),
      stored_models_(models),
      plans_(plans),
      nominal_(std::move(nominal)),
      algorithms_(std::move(algorithms)),
      fit_(std::move(fit)) {}

Status ModelBank::Load() {
  VGM_ASSIGN_OR_RETURN(const auto stored, stored_models_->CurrentModels());
  VGM_ASSIGN_OR_RETURN(const std::vector<StoredSample> samples, observations_->Samples(0));
  for (const std::string& name : algorithms_) {
    const auto it = stored.find(name);
    if (it == stored.end()) continue;  // RefitIfNeeded fits it
    // The fits are deterministic: refitting the model's own samples reproduces it.
    std::vector<StoredSample> used;
    for (const StoredSample& s : samples) {
      if (s.id <= it->second.last_sample_id) used.push_back(s);
    }
    VGM_ASSIGN_OR_RETURN(auto algorithm, MakeAlgorithm(name));
    VGM_RETURN_IF_ERROR(algorithm->Fit(nominal_, SamplesOf(used), fit_).WithContext(name));
    auto fitted = std::make_shared<FittedModel>();
    fitted->row = it->second;
    fitted->algorithm = std::move(algorithm);
    fitted->samples = std::move(used);
    std::lock_guard lock(mutex_);
    models_[name] = std::move(fitted);
  }
  return Status::Ok();
}

StatusOr<std::shared_ptr<const FittedModel>> ModelBank::Fit(
    const std::string& name, const std::vector<StoredSample>& samples) {
  VGM_ASSIGN_OR_RETURN(auto algorithm, MakeAlgorithm(name));
  VGM_RETURN_IF_ERROR(
      algorithm->Fit(nominal_, SamplesOf(samples), fit_).WithContext(name + " fit"));
  // The model's standard files (docs/interfaces.md §5) go into the database with its report.
  StoredModel row;
  row.algorithm = name;
  row.sample_count = static_cast<int>(samples.size());
  row.last_sample_id = samples.empty() ? 0 : samples.back().id;
  row.files = algorithm->Files();
  row.report_json = row.files.at("fit.json");
  row.files.erase("fit.json");
  const FitReport& report = algorithm->report();
  row.residual_before = report.residual_before;
  row.residual_after = report.residual_after;
  row.residual_unit = report.residual_unit;
  VGM_ASSIGN_OR_RETURN(row.id, stored_models_->InsertModel(row, "groundd"));
  auto fitted = std::make_shared<FittedModel>();
  fitted->row = row;
  fitted->algorithm = std::move(algorithm);
  fitted->samples = samples;
  return std::shared_ptr<const FittedModel>(std::move(fitted));
}

StatusOr<bool> ModelBank::RefitIfNeeded() {
  VGM_ASSIGN_OR_RETURN(const std::vector<StoredSample> samples, observations_->Samples(0));
  // A sweep whose poses are coming in (some are, its outcome is not): refit once, when its last
  // pose is in, rather than after every pull (each refit is a model row and seconds of CPU). A
  // sweep not yet begun (approved for a later sol) holds nothing back.
  bool have_all = true;
  {
    std::lock_guard lock(mutex_);
    for (const std::string& name : algorithms_) have_all = have_all && models_.count(name);
  }
  if (have_all) {
    std::set<uint64_t> arriving;
    for (const StoredSample& s : samples) arriving.insert(s.plan_sequence);
    VGM_ASSIGN_OR_RETURN(const std::vector<GroundPlan> plans, plans_->Plans());
    for (const GroundPlan& plan : plans) {
      if (plan.kind == "calibration" && !IsFinal(plan.state) && arriving.count(plan.sequence)) {
        return false;
      }
    }
  }
  const int64_t last = samples.empty() ? 0 : samples.back().id;
  bool refit = false;
  for (const std::string& name : algorithms_) {
    {
      std::lock_guard lock(mutex_);
      auto it = models_.find(name);
      if (it != models_.end() && it->second->row.last_sample_id == last) continue;
    }
    VGM_ASSIGN_OR_RETURN(auto fitted, Fit(name, samples));
    std::lock_guard lock(mutex_);
    models_[name] = std::move(fitted);
    refit = true;
  }
  return refit;
}

std::shared_ptr<const FittedModel> ModelBank::Get(const std::string& algorithm) const {
  std::lock_guard lock(mutex_);
  const auto it = models_.find(algorithm);
  return it == models_.end() ? nullptr : it->second;
}

std::vector<StoredModel> ModelBank::Rows() const {
  std::lock_guard lock(mutex_);
  std::vector<StoredModel> out;
  for (const std::string& name : algorithms_) {
    if (auto it = models_.find(name); it != models_.end()) out.push_back(it->second->row);
  }
  return out;
}

}  // namespace vgm
