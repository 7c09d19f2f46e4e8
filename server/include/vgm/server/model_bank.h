// The model bank: one fitted model per configured algorithm, refit on every calibration sample
// once a sweep is in, each fit stored (its files and report) in ground.db. Thread-safe: the
// planner reads models while the sync loop refits.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "vgm/algorithms/algorithm.h"
#include "vgm/storage/ground_repositories.h"

namespace vgm {

struct FittedModel {
  StoredModel row;
  std::unique_ptr<VgmAlgorithm> algorithm;
  std::vector<StoredSample> samples;  // what it was fit on, in order (its report's rows)
};

class ModelBank {
 public:
  // fit: how every algorithm is fit (the detector's stated sigma, above all).
  ModelBank(ObservationRepository* observations, ModelRepository* models, PlanRepository* plans,
            NominalSystem nominal, std::vector<std::string> algorithms, FitOptions fit = {});

  // The stored models, refit on their own samples (the fits are deterministic).
  Status Load();
  // Refits every algorithm whose model is behind the calibration samples, unless a calibration
  // sweep's poses are still coming in (then once, when its outcome is in); a sweep not yet begun
  // does not hold it back. True when anything was refit.
  StatusOr<bool> RefitIfNeeded();
  // nullptr when the algorithm has no model yet.
  std::shared_ptr<const FittedModel> Get(const std::string& algorithm) const;
  // The current models' rows, in configuration order.
  std::vector<StoredModel> Rows() const;
  const std::vector<std::string>& algorithms() const { return algorithms_; }

 private:
  StatusOr<std::shared_ptr<const FittedModel>> Fit(const std::string& name,
                                                   const std::vector<StoredSample>& samples);

  ObservationRepository* observations_;
  ModelRepository* stored_models_;
  PlanRepository* plans_;
  const NominalSystem nominal_;
  const std::vector<std::string> algorithms_;
  const FitOptions fit_;
  mutable std::mutex mutex_;
  std::map<std::string, std::shared_ptr<const FittedModel>> models_;
};

}  // namespace vgm
