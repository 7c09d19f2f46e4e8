#include "vgm/sim/evaluate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <numeric>
#include <random>

#include "vgm/camera/projection.h"
#include "vgm/stereo/triangulate.h"

namespace vgm {
namespace {

struct Accumulator {
  std::vector<double> paper_mm, true_mm;
  double camera_px_sum = 0;
  double predicted_sq_sum = 0;
  std::vector<double> predicted_mm;
  int failed = 0;

  Score Finish(int size) const {
    Score s;
    s.size = size;
    s.targets = static_cast<int>(paper_mm.size());
    s.failed = failed;
    auto mean_std = [](const std::vector<double>& x, double* mean, double* stddev) {
      *mean =
          x.empty() ? 0 : std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(x.size());
      double ss = 0;
      for (double v : x) ss += (v - *mean) * (v - *mean);
      *stddev = x.size() > 1 ? std::sqrt(ss / static_cast<double>(x.size() - 1)) : 0.0;
    };
    mean_std(paper_mm, &s.mean_mm, &s.std_mm);
    s.camera_px = paper_mm.empty() ? 0 : camera_px_sum / static_cast<double>(paper_mm.size());
    s.predicted_rms_mm =
        paper_mm.empty() ? 0 : std::sqrt(predicted_sq_sum / static_cast<double>(paper_mm.size()));
    if (true_mm.size() == predicted_mm.size()) {
      s.predicted_mm = predicted_mm;
      s.each_true_mm = true_mm;
    }
    if (!true_mm.empty()) {
      double mean, stddev;
      mean_std(true_mm, &mean, &stddev);
      s.true_mean_mm = mean;
      s.true_std_mm = stddev;
    }
    return s;
  }
};

// The first `size` training rows of the nested order.
std::vector<Sample> NestedSubset(const std::vector<Sample>& train, const std::vector<int>& order,
                                 int size) {
  std::vector<Sample> subset;
  for (int i = 0; i < size; ++i)
    subset.push_back(train[static_cast<size_t>(order[static_cast<size_t>(i)])]);
  return subset;
}

// Scores one command for one test row.
void ScoreCommand(const NominalSystem& nominal, const DhChain& nominal_chain,
                  const SimulatedTruth* truth, const Sample& test,
                  const Eigen::Vector3d* p_true_test, const Eigen::VectorXd& q_vgm,
                  Accumulator* acc) {
  const Eigen::Vector3d p_vgm = nominal_chain.ToolPosition(q_vgm);
  const Eigen::Vector3d p_test = nominal_chain.ToolPosition(test.q);
  acc->paper_mm.push_back(1000 * (p_vgm - p_test).norm());
  double camera = 0;
  for (const CameraModel* c : {&nominal.left, &nominal.right}) {
    const auto a = ProjectToPixel(*c, p_vgm);
    const auto b = ProjectToPixel(*c, p_test);
    camera += a.ok() && b.ok() ? (*a - *b).norm() : 0.0;
  }
  acc->camera_px_sum += camera / 2;
  if (truth != nullptr && p_true_test != nullptr) {
    acc->true_mm.push_back(1000 * (truth->Settle(q_vgm).p_Rover - *p_true_test).norm());
  }
}

// The oracle: triangulate with the true cameras, invert the true arm (droop and backlash
// included). What is left is detection noise and encoder quantisation (and, when a command is
// executed, the trajectory generator's errors).
class Oracle {
 public:
  Oracle(const Dataset& dataset, const SimulatedTruth& truth)
      : truth_(truth), chain_(dataset.nominal.arm) {
    for (const Sample& s : dataset.train) {
      train_positions_.push_back(chain_.ToolPosition(s.q));
      train_poses_.push_back(s.q);
    }
  }

  StatusOr<Eigen::VectorXd> Command(const Eigen::Vector2d& uv_left,
                                    const Eigen::Vector2d& uv_right) const {
    VGM_ASSIGN_OR_RETURN(
        const StereoPoint point,
        Triangulate(truth_.truth().left, truth_.truth().right, uv_left, uv_right, 0.0));
    // The same redundancy rule as the algorithms: the nearest training poses.
    const Eigen::VectorXd reference =
        ReferencePose(train_positions_, train_poses_, point.p_Rover, chain_.MidRange());
    return truth_.SolveTrue(point.p_Rover, reference);
  }

 private:
  const SimulatedTruth& truth_;
  DhChain chain_;
  std::vector<Eigen::Vector3d> train_positions_;
  std::vector<Eigen::VectorXd> train_poses_;
};

}  // namespace

std::vector<int> NestedOrder(int train_count, uint64_t seed) {
  std::vector<int> order(static_cast<size_t>(train_count));
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  return order;
}

StatusOr<Evaluation> EvaluateStatic(const Dataset& dataset, const DatasetTruth* dataset_truth,
                                    const EvaluateOptions& options) {
  const SimulatedTruth* truth = dataset_truth ? &dataset_truth->model : nullptr;
  const int train_count = static_cast<int>(dataset.train.size());
  for (int size : options.sizes) {
    if (size < 0 || size > train_count) {
      return InvalidInput("training size " + std::to_string(size) + " is outside 0.." +
                          std::to_string(train_count) + " (the training samples in " + dataset.dir +
                          "/train.csv)");
    }
  }
  const std::vector<Eigen::Vector3d> p_true_test =
      dataset_truth ? dataset_truth->p_test_Rover : std::vector<Eigen::Vector3d>();
  const std::vector<int> order = NestedOrder(train_count, options.seed);
  const DhChain nominal_chain(dataset.nominal.arm);
  Evaluation evaluation;
  for (const std::string& name : options.algorithms) {
    for (int size : options.sizes) {
      const std::vector<Sample> subset = NestedSubset(dataset.train, order, size);
      VGM_ASSIGN_OR_RETURN(std::unique_ptr<VgmAlgorithm> algorithm, MakeAlgorithm(name));
      const auto start = std::chrono::steady_clock::now();
      if (const Status fit = algorithm->Fit(dataset.nominal, subset, options.fit); !fit.ok()) {
        Score refused;
        refused.size = size;
        refused.failed = static_cast<int>(dataset.test.size());
        refused.fit_error = fit.message();
        evaluation.scores[name].push_back(refused);
        continue;
      }
      const double fit_ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
              .count();
      Accumulator acc;
      for (size_t t = 0; t < dataset.test.size(); ++t) {
        const Sample& test = dataset.test[t];
        auto proposal = algorithm->Propose(test.uv_left, test.uv_right);
        if (!proposal.ok()) {
          ++acc.failed;
          continue;
        }
        // The test row's move approached each joint from the side it records: so does this one.
        ScoreCommand(dataset.nominal, nominal_chain, truth, test, truth ? &p_true_test[t] : nullptr,
                     proposal->CommandApproaching(test.approach), &acc);
        acc.predicted_sq_sum += proposal->predicted_residual_mm * proposal->predicted_residual_mm;
        acc.predicted_mm.push_back(proposal->predicted_residual_mm);
      }
      Score score = acc.Finish(size);
      score.fit_ms = fit_ms;
      evaluation.scores[name].push_back(score);
    }
  }
  if (truth != nullptr) {
    const Oracle oracle(dataset, *truth);
    Accumulator acc;
    for (size_t t = 0; t < dataset.test.size(); ++t) {
      const Sample& test = dataset.test[t];
      auto q = oracle.Command(test.uv_left, test.uv_right);
      if (!q.ok()) {
        ++acc.failed;
        continue;
      }
      ScoreCommand(dataset.nominal, nominal_chain, truth, test, &p_true_test[t], *q, &acc);
    }
    evaluation.oracle = acc.Finish(train_count);
  }
  return evaluation;
}

std::vector<double> OnlineTrace::MeanPerIteration() const {
  std::vector<double> out;
  for (const auto& row : true_mm) {
    out.push_back(row.empty() ? 0.0
                              : std::accumulate(row.begin(), row.end(), 0.0) /
                                    static_cast<double>(row.size()));
  }
  return out;
}

StatusOr<OnlineEvaluation> EvaluateOnline(const Dataset& dataset, const DatasetTruth& truth,
                                          const OnlineOptions& options) {
  const int train_count = static_cast<int>(dataset.train.size());
  const int test_count = static_cast<int>(dataset.test.size());
  if (options.targets < 1 || options.targets > test_count) {
    return InvalidInput("online: " + std::to_string(options.targets) + " targets from " +
                        std::to_string(test_count) + " test samples");
  }
  if (options.iterations < 1) return InvalidInput("online: iterations must be at least 1");
  for (int size : options.sizes) {
    if (size < 0 || size > train_count) {
      return InvalidInput("training size " + std::to_string(size) + " is outside 0.." +
                          std::to_string(train_count));
    }
  }
  std::vector<int> rows;
  for (int k = 0; k < options.targets; ++k) {
    rows.push_back(options.targets == 1 ? 0 : k * (test_count - 1) / (options.targets - 1));
  }
  // Each target's steps: propose (from the online samples so far), execute on the truth, observe.
  // The same execution and detection noise for every algorithm, and the oracle, at a given step.
  using Propose = std::function<StatusOr<Eigen::VectorXd>(const Sample& target,
                                                          const std::vector<Sample>& online)>;
  auto run = [&](const std::string& name, int size,
                 const Propose& propose) -> StatusOr<OnlineTrace> {
    OnlineTrace trace;
    trace.size = size;
    trace.target_rows = rows;
    trace.true_mm.assign(static_cast<size_t>(options.iterations), {});
    for (int row : rows) {
      const Sample& target = dataset.test[static_cast<size_t>(row)];
      const Eigen::Vector3d& p_goal = truth.p_test_Rover[static_cast<size_t>(row)];
      std::mt19937_64 rng(options.seed * 1000003ULL + static_cast<uint64_t>(row));
      std::vector<Sample> online;
      for (int it = 0; it < options.iterations; ++it) {
        auto q = propose(target, online);
        if (!q.ok()) {
          return q.status().WithContext(name + " online step " + std::to_string(it + 1) +
                                        " for test row " + std::to_string(row + 1));
        }
        const Execution execution = truth.model.Execute(*q, rng);
        trace.true_mm[static_cast<size_t>(it)].push_back(1000 *
                                                         (execution.p_Rover - p_goal).norm());
        auto seen = truth.model.Observe(execution, rng, 0.0);
        if (!seen.ok()) return seen.status().WithContext("online observation");
        online.push_back(*seen);
      }
    }
    return trace;
  };
  const std::vector<int> order = NestedOrder(train_count, options.seed);
  OnlineEvaluation out;
  for (const std::string& name : options.algorithms) {
    for (int size : options.sizes) {
      const std::vector<Sample> subset = NestedSubset(dataset.train, order, size);
      VGM_ASSIGN_OR_RETURN(std::unique_ptr<VgmAlgorithm> algorithm, MakeAlgorithm(name));
      VGM_RETURN_IF_ERROR(algorithm->Fit(dataset.nominal, subset, options.fit));
      VGM_ASSIGN_OR_RETURN(OnlineTrace trace,
                           run(name, size,
                               [&](const Sample& target,
                                   const std::vector<Sample>& online) -> StatusOr<Eigen::VectorXd> {
                                 VGM_ASSIGN_OR_RETURN(const Proposal proposal,
                                                      algorithm->ProposeOnline(
                                                          target.uv_left, target.uv_right, online));
                                 return proposal.CommandApproaching(target.approach);
                               }));
      out.traces[name].push_back(std::move(trace));
    }
  }
  // The oracle needs no online sample: at each step it commands the same pose, and what it misses
  // by is what that step's execution adds (a trajectory error) to the static floor.
  const Oracle oracle(dataset, truth.model);
  VGM_ASSIGN_OR_RETURN(
      out.oracle, run("oracle", train_count, [&](const Sample& target, const std::vector<Sample>&) {
        return oracle.Command(target.uv_left, target.uv_right);
      }));
  return out;
}

}  // namespace vgm
