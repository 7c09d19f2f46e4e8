#include "vgm/sim/collect.h"

#include <algorithm>
#include <cstdio>
#include <optional>
#include <random>

#include "vgm/imaging/fiducial.h"
#include "vgm/stereo/stereo_outliers.h"

namespace vgm {

StatusOr<Collection> CollectGrid(const SimulatedTruth& truth,
                                 const std::vector<Eigen::Vector3d>& grid, uint64_t seed,
                                 double margin_px, const ImagingOptions* imaging) {
  if (grid.size() < 3) return InvalidInput("the grid has fewer than 3 targets");
  const NominalSystem& nominal = truth.nominal();
  const DhChain nominal_chain(nominal.arm);
  const Eigen::Vector3d p_cameras_Rover = 0.5 * (nominal.left.c + nominal.right.c);
  Collection out;
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
  std::vector<std::optional<Sample>> samples;  // by grid index; none if left out
  std::vector<Eigen::Vector3d> p_true;
  for (size_t i = 0; i < grid.size(); ++i) {
    const std::string where = "grid target " + std::to_string(i + 1);
    auto q = SolvePresenting(nominal_chain, grid[i], p_cameras_Rover, truth.stow());
    if (!q.ok()) return q.status().WithContext(where);
    const Execution execution = truth.Execute(*q, rng);
    StatusOr<Sample> sample = InvalidInput("unobserved");
    if (imaging) {
      char stem[32];
      std::snprintf(stem, sizeof(stem), "grid_%03zu", i + 1);
      auto imaged = ObserveByImaging(truth, execution, rng, margin_px, *imaging, stem);
      if (!imaged.ok()) return imaged.status().WithContext(where);
      if (!imaged->refused.empty()) {
        out.refused.emplace_back(i, imaged->refused);
        samples.emplace_back();
        p_true.push_back(execution.p_Rover);
        continue;
      }
      sample = imaged->sample;
      out.retakes += imaged->retakes;
      out.link_shadowed += imaged->link_shadowed;
      for (const auto& e : imaged->error_px) out.detection_error_px.push_back(e.norm());
      out.detection_grid_index.push_back(i);
    } else {
      sample = truth.Observe(execution, rng, margin_px);
    }
    if (!sample.ok()) return sample.status().WithContext(where);
    if (!nominal.arm.CheckLimits(sample->q).ok()) {
      return NoSolution(where + ": the executed pose leaves the joint limits");
    }
    samples.push_back(*sample);
    p_true.push_back(execution.p_Rover);
  }
  if (imaging) {
    std::vector<size_t> seen;
    std::vector<Sample> imaged;
    for (size_t i = 0; i < samples.size(); ++i) {
      if (!samples[i]) continue;
      seen.push_back(i);
      imaged.push_back(*samples[i]);
    }
    auto disagree = StereoOutliers(nominal, imaged);
    if (!disagree.ok()) return disagree.status();
    for (auto& [k, reason] : *disagree) {
      out.refused.emplace_back(seen[k], std::move(reason));
      samples[seen[k]].reset();
    }
    std::sort(out.refused.begin(), out.refused.end());
  }
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : grid) centre += p;
  centre /= static_cast<double>(grid.size());
  for (size_t i = 1; i < grid.size(); ++i) {
    if ((grid[i] - centre).norm() > (grid[out.excluded] - centre).norm() + 1e-12) out.excluded = i;
  }
  std::vector<size_t> order;
  for (size_t i = 0; i < grid.size(); ++i) {
    if (i != out.excluded && samples[i]) order.push_back(i);  // none: every take refused
  }
  if (order.size() < 2) return NoSolution("fewer than 2 targets observed");
  std::shuffle(order.begin(), order.end(), rng);
  const size_t train_count = (order.size() + 1) / 2;
  for (size_t k = 0; k < order.size(); ++k) {
    const bool is_train = k < train_count;
    (is_train ? out.train : out.test).push_back(*samples[order[k]]);
    (is_train ? out.train_p_true_Rover : out.test_p_true_Rover).push_back(p_true[order[k]]);
    (is_train ? out.train_grid_index : out.test_grid_index).push_back(order[k]);
  }
  return out;
}

}  // namespace vgm
