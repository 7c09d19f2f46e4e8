// The paper's static comparison (its Section 3.1.2, Table 1 and Fig. 6): each algorithm is fit
// on nested random subsets of the training samples and proposes a command for every test
// target; the result is scored by the paper's metric and, where the data set has a simulated
// truth, by the true one.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "vgm/algorithms/algorithm.h"
#include "vgm/sim/simulated_truth.h"

namespace vgm {

struct Score {
  int size = 0;        // training samples used
  int targets = 0;     // test rows scored
  int failed = 0;      // test rows without a proposal (out of reach or view)
  double mean_mm = 0;  // workspace residual ||FK_nom(q_vgm) - FK_nom(q_test)||
  double std_mm = 0;
  double camera_px = 0;  // mean image distance of those two points through the nominal cameras
  std::optional<double> true_mean_mm;  // ||p_true(q_vgm) - p_true(test)||, with a truth
  std::optional<double> true_std_mm;
  double fit_ms = 0;            // time to fit
  double predicted_rms_mm = 0;  // RMS of the proposals' predicted residuals (1 sigma)
  // Per test row, with a truth: each proposal's predicted residual and its true miss.
  std::vector<double> predicted_mm, each_true_mm;
  // Why the fit was refused (then no row was proposed): one refused fit does not end the
  // comparison of the others.
  std::string fit_error;
};

struct EvaluateOptions {
  std::vector<int> sizes = {1, 5, 10, 25, 50};
  uint64_t seed = 1;
  std::vector<std::string> algorithms = PaperAlgorithms();
  FitOptions fit;
};

struct Evaluation {
  std::map<std::string, std::vector<Score>> scores;  // algorithm -> one Score per size
  std::optional<Score> oracle;  // knows the true models: the floor detection noise leaves
};

// The nested subsets: a seeded permutation of the training rows, cut at each size.
std::vector<int> NestedOrder(int train_count, uint64_t seed);

// The online study (the paper's Figs. 7 and 8): for a few test targets, the static proposal is
// executed on the simulated truth and observed; each observation joins the online samples for the
// next proposal. Needs a truth.
struct OnlineOptions {
  std::vector<int> sizes = {1, 5, 10, 25, 50};
  std::vector<std::string> algorithms = {"hips", "epec", "dhtune"};
  int iterations = 4;  // step 1 is the static proposal
  int targets = 4;     // test rows spread evenly through the (shuffled) test set
  uint64_t seed = 1;
  FitOptions fit;
};

struct OnlineTrace {
  int size = 0;
  std::vector<int> target_rows;
  // [iteration][target]: ||p_true(executed) - p_true(target)|| (mm)
  std::vector<std::vector<double>> true_mm;
  std::vector<double> MeanPerIteration() const;
};

struct OnlineEvaluation {
  std::map<std::string, std::vector<OnlineTrace>> traces;  // algorithm -> one per size
  // The true models' command executed with the same noise at each step: each step's floor.
  OnlineTrace oracle;
};

StatusOr<OnlineEvaluation> EvaluateOnline(const Dataset& dataset, const DatasetTruth& truth,
                                          const OnlineOptions& options);

StatusOr<Evaluation> EvaluateStatic(const Dataset& dataset, const DatasetTruth* truth,
                                    const EvaluateOptions& options);

}  // namespace vgm
