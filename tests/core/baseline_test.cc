#include "vgm/algorithms/baseline.h"

#include <gtest/gtest.h>

#include "science_fixtures.h"
#include "vgm/sim/evaluate.h"

namespace vgm {
namespace {

Evaluation EvaluateOn(const Dataset& dataset, const DatasetTruth& truth,
                      std::vector<std::string> algorithms) {
  EvaluateOptions options;
  options.algorithms = std::move(algorithms);
  options.sizes = {50};
  return EvaluateStatic(dataset, &truth, options).value();
}

double TrueMean(const Evaluation& e, const std::string& alg) {
  const Score& s = e.scores.at(alg).back();
  EXPECT_EQ(s.fit_error, "") << alg;
  return s.true_mean_mm.value_or(1e9);
}

TEST(PlainFits, RecoverWhatTheirModelsHoldFromExactDetections) {
  // Camera errors alone for HIPS, DH errors alone for DHTune, exact detections: each
  // straightforward fit must reach well below a tenth of the flight standard's miss.
  for (const auto& [errors, alg] :
       {std::pair{"camera,mount", "hips-plain"},
        std::pair{"joint_offsets,link_lengths,twists", "dhtune-plain"}}) {
    SCOPED_TRACE(alg);
    const auto data = testing::Simulate(errors, 21);
    const Evaluation e = EvaluateOn(data.dataset, data.dataset_truth, {"flight", alg});
    EXPECT_GT(TrueMean(e, "flight"), 2.0);
    EXPECT_LT(TrueMean(e, alg), 0.05 * TrueMean(e, "flight"));
  }
}

TEST(PlainFits, VgmsHipsAndDhTuneAreNoWorseWithEveryErrorOn) {
  // One seed here; docs/results.md compares five seeds on every testbed and error form.
  const auto data = testing::Simulate("all", 22);
  const Evaluation e = EvaluateOn(data.dataset, data.dataset_truth,
                                  {"hips", "hips-plain", "dhtune", "dhtune-plain"});
  EXPECT_LE(TrueMean(e, "hips"), 1.05 * TrueMean(e, "hips-plain"));
  EXPECT_LE(TrueMean(e, "dhtune"), 1.05 * TrueMean(e, "dhtune-plain"));
}

TEST(PlainFits, AreNeitherPaperNorCandidateAlgorithms) {
  for (const std::string& name : BaselineAlgorithms()) {
    EXPECT_TRUE(MakeAlgorithm(name).ok()) << name;
    for (const auto* list : {&PaperAlgorithms(), &CandidateAlgorithms()}) {
      EXPECT_EQ(std::count(list->begin(), list->end(), name), 0) << name;
    }
  }
}

TEST(Evaluate, ReportsARefusedFitAndStillScoresTheOthers) {
  // A training row whose rays meet behind the cameras cannot be triangulated: the workspace
  // fit refuses it by row; vgm's DHTune, measured in pixels, fits; the comparison goes on.
  auto data = testing::Simulate("all", 23);
  // (Swapped, the pair has a negative disparity.)
  std::swap(data.dataset.train[7].uv_left, data.dataset.train[7].uv_right);
  const int all = static_cast<int>(data.dataset.train.size());
  const Evaluation e =
      EvaluateStatic(data.dataset, &data.dataset_truth,
                     EvaluateOptions{.sizes = {all}, .algorithms = {"dhtune-plain", "dhtune"}})
          .value();
  const Score& refused = e.scores.at("dhtune-plain").back();
  // (The row is the fit's own: the evaluation's shuffled subset.)
  EXPECT_NE(refused.fit_error.find("plain DHTune: training row"), std::string::npos)
      << refused.fit_error;
  EXPECT_NE(refused.fit_error.find("behind"), std::string::npos) << refused.fit_error;
  EXPECT_EQ(refused.failed, static_cast<int>(data.dataset.test.size()));
  EXPECT_EQ(refused.targets, 0);
  EXPECT_EQ(e.scores.at("dhtune").back().fit_error, "");
  EXPECT_GT(e.scores.at("dhtune").back().targets, 0);
}

}  // namespace
}  // namespace vgm
