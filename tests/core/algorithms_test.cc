#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <random>

#include "algorithms/joint_reprojection.h"
#include "science_fixtures.h"
#include "vgm/algorithms/algorithm.h"
#include "vgm/algorithms/auto_select.h"
#include "vgm/algorithms/dhtune.h"
#include "vgm/algorithms/epec.h"
#include "vgm/algorithms/hips.h"
#include "vgm/algorithms/joint.h"
#include "vgm/arm/dh_template.h"
#include "vgm/sim/evaluate.h"

namespace vgm {
namespace {

double Mean(const Evaluation& e, const std::string& alg, bool true_metric = false) {
  const Score& s = e.scores.at(alg).back();
  return true_metric ? *s.true_mean_mm : s.mean_mm;
}

Evaluation EvaluateOn(const testing::SimulatedData& data, std::vector<std::string> algorithms,
                      std::vector<int> sizes = {50}) {
  EvaluateOptions options;
  options.algorithms = std::move(algorithms);
  options.sizes = std::move(sizes);
  Evaluation e = EvaluateStatic(data.dataset, &data.dataset_truth, options).value();
  for (const auto& [name, scores] : e.scores) {
    for (const Score& s : scores) EXPECT_EQ(s.fit_error, "") << name << " n=" << s.size;
  }
  return e;
}

TEST(Hips, RecoversCamerasFromNoiselessSamples) {
  // Only the cameras are wrong and detection is exact: HIPS must find the true cameras.
  const auto data = testing::Simulate("camera,mount", 11);
  HipsAlgorithm hips;
  ASSERT_TRUE(hips.Fit(data.dataset.nominal, data.dataset.train, {}).ok());
  // The prior toward the nominal model leaves a bias of a few thousandths of a pixel.
  EXPECT_LT(hips.report().residual_after, 0.01);  // px
  const Evaluation e = EvaluateOn(data, {"flight", "hips"});
  EXPECT_GT(Mean(e, "flight"), 3.0);
  EXPECT_LT(Mean(e, "hips"), 0.02);
}

TEST(DhTune, RecoversJointOffsetsFromNoiselessSamples) {
  const auto data = testing::Simulate("joint_offsets", 12);
  DhTuneAlgorithm dhtune;
  ASSERT_TRUE(dhtune.Fit(data.dataset.nominal, data.dataset.train, {}).ok());
  EXPECT_LT(dhtune.report().residual_after, 0.01);  // px, the prior's bias
  const Evaluation e = EvaluateOn(data, {"flight", "dhtune"});
  EXPECT_GT(Mean(e, "flight"), 1.0);
  EXPECT_LT(Mean(e, "dhtune", true), 0.02);
}

TEST(Joint, ModelsDroopThatNoDhTableHolds) {
  const auto data = testing::Simulate("droop,link_lengths", 13);
  JointAlgorithm joint;
  ASSERT_TRUE(joint.Fit(data.dataset.nominal, data.dataset.train, {}).ok());
  EXPECT_LT(joint.report().residual_after, 0.01);
  const Evaluation e = EvaluateOn(data, {"dhtune", "joint"});
  EXPECT_LT(Mean(e, "joint", true), 0.05);
  EXPECT_LE(Mean(e, "joint", true), Mean(e, "dhtune", true));
}

TEST(Joint, ModelsBacklashFromTheRecordedApproach) {
  // A 0.1 deg deadband: the links lag the servos by 0.05 deg on the side they were driven from.
  const auto data = testing::Simulate("backlash,link_lengths", 14);
  ASSERT_EQ(data.dataset.train.front().approach.size(), 5);
  JointAlgorithm joint;
  ASSERT_TRUE(joint.Fit(data.dataset.nominal, data.dataset.train, {}).ok());
  ASSERT_EQ(joint.backlash().size(), 5);
  const double half_deadband = 0.05 * M_PI / 180;
  // A joint the grid drives to both sides of stow shows its backlash; for one always approached
  // from the same side it is one more offset, and the fit may split the two either way.
  int both_sides = 0;
  for (int i = 0; i < 5; ++i) {
    int up = 0, down = 0;
    for (const Sample& s : data.dataset.train) (s.approach[i] > 0 ? up : down) += 1;
    if (up < 5 || down < 5) continue;
    ++both_sides;
    EXPECT_NEAR(joint.backlash()[i], half_deadband, 0.1 * half_deadband) << "joint " << i + 1;
  }
  ASSERT_GE(both_sides, 1);
  EXPECT_LT(joint.report().residual_after, 0.01);
  const Evaluation with = EvaluateOn(data, {"joint"});
  // The same samples without their approach: the lag is an error no parameter holds.
  testing::SimulatedData blind = data;
  for (auto* rows : {&blind.dataset.train, &blind.dataset.test}) {
    for (Sample& s : *rows) s.approach.resize(0);
  }
  const Evaluation without = EvaluateOn(blind, {"joint"});
  EXPECT_LT(Mean(with, "joint", true), 0.05);
  EXPECT_GT(Mean(without, "joint", true), 3 * Mean(with, "joint", true));
}

TEST(Epec, ReproducesItsTrainingPointsExactly) {
  const auto data = testing::Simulate("all", 14);
  EpecAlgorithm epec;
  ASSERT_TRUE(epec.Fit(data.dataset.nominal, data.dataset.train, {}).ok());
  ASSERT_EQ(epec.table().size(), 50u);
  const DhChain chain(data.dataset.nominal.arm);
  for (const Sample& s : data.dataset.train) {
    const Proposal p = epec.Propose(s.uv_left, s.uv_right).value();
    // P_vis + CV(P_vis) = P_kin: the command is the training pose's own position.
    EXPECT_LE((chain.ToolPosition(p.q) - chain.ToolPosition(s.q)).norm(), 1e-7);
  }
}

TEST(Algorithms, PaperOrderWithThePapersErrorMix) {
  const auto data = testing::Simulate("camera,mount,joint_offsets,quantization,detection", 15);
  const Evaluation e = EvaluateOn(data, {"flight", "hips", "epec", "dhtune"});
  const double floor = e.oracle->mean_mm;
  EXPECT_GT(Mean(e, "flight"), 5 * Mean(e, "dhtune"));
  EXPECT_GT(Mean(e, "flight"), 5 * Mean(e, "epec"));
  EXPECT_LT(Mean(e, "hips"), Mean(e, "epec"));
  EXPECT_LT(Mean(e, "hips"), Mean(e, "dhtune"));
  // One seed; docs/results.md reports the mean over five against the 1.25x target.
  EXPECT_LT(Mean(e, "hips"), 2.0 * floor);
}

TEST(Algorithms, EveryOneWorksFromOneSampleAndStaysNearFlightOrBetter) {
  const auto data = testing::Simulate("all", 16);
  const Evaluation e = EvaluateOn(data, CandidateAlgorithms(), {0, 1, 5});
  const double flight = e.scores.at("flight")[0].mean_mm;
  for (const std::string& alg : CandidateAlgorithms()) {
    for (const Score& s : e.scores.at(alg)) {
      SCOPED_TRACE(alg + " n=" + std::to_string(s.size));
      EXPECT_EQ(s.failed, 0);
      EXPECT_LT(s.mean_mm, 1.1 * flight);
    }
    // With no samples there is nothing to learn from: every algorithm is the flight standard.
    EXPECT_NEAR(e.scores.at(alg)[0].mean_mm, flight, 1e-6) << alg;
  }
}

TEST(Algorithms, SurviveAGrosslyWrongDetectionAndReportIt) {
  auto data = testing::Simulate("camera,mount,joint_offsets,detection", 17);
  auto corrupted = data;
  corrupted.dataset.train[7].uv_left += Eigen::Vector2d(40.0, -25.0);
  for (const char* name : {"hips", "dhtune", "joint", "epec", "epec-interp"}) {
    SCOPED_TRACE(name);
    auto algorithm = MakeAlgorithm(name).value();
    ASSERT_TRUE(algorithm->Fit(corrupted.dataset.nominal, corrupted.dataset.train, {}).ok());
    const auto& down = algorithm->report().downweighted;
    EXPECT_NE(std::find(down.begin(), down.end(), 7), down.end());
    EXPECT_LE(down.size(), 3u);
    const double clean = Mean(EvaluateOn(data, {name}), name);
    const double dirty = Mean(EvaluateOn(corrupted, {name}), name);
    EXPECT_LT(dirty, 1.3 * clean + 0.05);
  }
}

TEST(Algorithms, OnlineFormsConvergeTowardTheFloor) {
  const auto data = testing::Simulate("camera,mount,joint_offsets,quantization,detection", 18);
  OnlineOptions options;
  options.sizes = {1};  // a static start far from the floor
  options.algorithms = {"hips", "epec"};
  const OnlineEvaluation online = EvaluateOnline(data.dataset, data.dataset_truth, options).value();
  const double floor = EvaluateOn(data, {"flight"}).oracle->true_mean_mm.value();
  for (const char* name : {"hips", "epec"}) {
    const std::vector<double> steps = online.traces.at(name)[0].MeanPerIteration();
    ASSERT_EQ(steps.size(), 4u);
    EXPECT_LT(steps[2], steps[0]) << name;
    EXPECT_LT(steps[2], 2.0 * floor + 0.1) << name;
  }
}

TEST(Auto, ChoosesByCrossValidationAndReportsEveryCandidate) {
  auto data = testing::Simulate("link_lengths,detection", 19);
  data.dataset.train.resize(20);  // leave-one-out costs n fits per candidate: keep it quick
  AutoAlgorithm chooser;
  ASSERT_TRUE(chooser.Fit(data.dataset.nominal, data.dataset.train, {}).ok());
  EXPECT_EQ(chooser.report().selected_by, "auto");
  const auto& cv = chooser.report().cross_validated_mm;
  ASSERT_EQ(cv.size(), CandidateAlgorithms().size());
  const auto& se = chooser.report().cross_validated_se_mm;
  ASSERT_EQ(se.size(), cv.size());
  for (const auto& [name, score] : cv) {
    EXPECT_LE(cv.at(chooser.chosen()), score) << name;
    EXPECT_GT(se.at(name), 0.0) << name;
  }
  // Non-rigid arm errors: a camera refit (HIPS) cannot hold them, and cross-validation sees it.
  EXPECT_LT(cv.at(chooser.chosen()), cv.at("hips"));
  // On the test set too the choice beats the camera refit. (How often it is the test set's
  // very best is measured, not asserted: docs/results.md, ablation table.)
  const Evaluation e = EvaluateOn(data, CandidateAlgorithms(), {20});
  EXPECT_LT(Mean(e, chooser.chosen()), Mean(e, "hips"));
  EXPECT_LT(Mean(e, chooser.chosen()), 0.2 * Mean(e, "flight"));
}

TEST(Samples, RejectBadRowsWithFileAndLine) {
  const NominalSystem nominal = testing::TestbedSystem();
  const std::string header = "q1,q2,q3,q4,q5,ul,vl,ur,vr\n";
  auto expect = [&](const std::string& text, const std::string& needle) {
    const auto samples = ParseSamples(text, "train.csv", nominal);
    ASSERT_FALSE(samples.ok());
    EXPECT_NE(samples.status().message().find(needle), std::string::npos)
        << samples.status().message();
  };
  expect(header + "0,1,-2,0,1,300,200,250,200\n9,1,-2,0,1,300,200,250,200\n",
         "train.csv:3: joint 1 (shoulder_azimuth) = 9 rad is outside its limits");
  expect(header + "0,1,-2,0,1,300,200,700,200\n", "train.csv:2: right pixel (700, 200) is outside");
  expect(header + "0,1,-2,0,1,300,200,250\n", "train.csv:2: expected 9 columns, got 8");
  expect("q1,q2,q3,ul,vl,ur,vr\n", "train.csv:1: expected the header");
  expect(header + "0,1,-2,0,1,300,nan,250,200\n", "column 'vl': 'nan' is not finite");
}

TEST(Samples, CarryTheirApproachInACompanionFile) {
  const NominalSystem nominal = testing::TestbedSystem();
  const std::string dir = ::testing::TempDir() + "/vgm_approach";
  std::filesystem::create_directories(dir);
  std::vector<Sample> samples(2);
  for (int i = 0; i < 2; ++i) {
    samples[i].q = Eigen::VectorXd::Constant(5, 0.1 * i);
    samples[i].uv_left = {300, 200};
    samples[i].uv_right = {250, 200};
    samples[i].approach = Eigen::VectorXd::Constant(5, i == 0 ? 1.0 : -1.0);
  }
  samples[1].approach[2] = 0;
  ASSERT_TRUE(WriteSamples(dir + "/train.csv", samples, 5).ok());
  EXPECT_EQ(ApproachPath(dir + "/train.csv"), dir + "/train_approach.csv");
  const auto read = ReadSamples(dir + "/train.csv", nominal);
  ASSERT_TRUE(read.ok()) << read.status().message();
  ASSERT_EQ(read->size(), 2u);
  for (int i = 0; i < 2; ++i) EXPECT_EQ((*read)[i].approach, samples[i].approach) << i;

  // Samples without an approach leave no stale companion behind to be read with them.
  for (Sample& s : samples) s.approach.resize(0);
  ASSERT_TRUE(WriteSamples(dir + "/train.csv", samples, 5).ok());
  EXPECT_FALSE(std::filesystem::exists(dir + "/train_approach.csv"));
  EXPECT_EQ(ReadSamples(dir + "/train.csv", nominal)->front().approach.size(), 0);

  auto refused = [&](const std::string& text, const std::string& needle) {
    std::vector<Sample> rows = samples;
    const Status status = ParseApproach(text, "train_approach.csv", 5, &rows);
    ASSERT_FALSE(status.ok());
    EXPECT_NE(status.message().find(needle), std::string::npos) << status.message();
  };
  const std::string header = "a1,a2,a3,a4,a5\n";
  refused(header + "1,1,1,1,1\n1,0.5,1,1,1\n",
          "train_approach.csv:3: a2 is 0.5; an approach is -1, 0 or 1");
  refused(header + "1,1,1,1,1\n", "1 approach rows for 2 samples");
  refused(header + "1,1,1,1\n1,1,1,1,1\n", "train_approach.csv:2: expected 5 columns, got 4");
}

}  // namespace
}  // namespace vgm

namespace vgm {
namespace {

TEST(PredictedResidual, IsFiniteAndShrinksWithTrainingData) {
  const auto data = testing::Simulate("camera,mount,joint_offsets,quantization,detection", 21);
  for (const std::string& name : CandidateAlgorithms()) {
    SCOPED_TRACE(name);
    double rms[2];
    int k = 0;
    for (int n : {5, 50}) {
      std::vector<Sample> subset(data.dataset.train.begin(), data.dataset.train.begin() + n);
      auto algorithm = MakeAlgorithm(name).value();
      FitOptions first_order;  // the covariance part, before cross-validation scales it
      first_order.prediction_folds = 0;
      ASSERT_TRUE(algorithm->Fit(data.dataset.nominal, subset, first_order).ok());
      double sum = 0;
      for (const Sample& t : data.dataset.test) {
        const Proposal p = algorithm->Propose(t.uv_left, t.uv_right).value();
        ASSERT_TRUE(std::isfinite(p.predicted_residual_mm));
        ASSERT_GT(p.predicted_residual_mm, 0.0);
        sum += p.predicted_residual_mm * p.predicted_residual_mm;
      }
      rms[k++] = std::sqrt(sum / static_cast<double>(data.dataset.test.size()));
    }
    // A least-squares model is more certain with ten times the data; the others are unchanged.
    if (name == "hips" || name == "dhtune" || name == "joint") EXPECT_LT(rms[1], rms[0]);
  }
}

TEST(PredictedResidual, FlightWithoutSamplesScalesWithTheStatedDetectionNoise) {
  const auto data = testing::Simulate("all", 22);
  const Sample& t = data.dataset.test[0];
  FitOptions a, b;
  b.sigma_px = 0.5;
  auto flight_a = MakeAlgorithm("flight").value();
  auto flight_b = MakeAlgorithm("flight").value();
  ASSERT_TRUE(flight_a->Fit(data.dataset.nominal, {}, a).ok());
  ASSERT_TRUE(flight_b->Fit(data.dataset.nominal, {}, b).ok());
  const double pa = flight_a->Propose(t.uv_left, t.uv_right).value().predicted_residual_mm;
  const double pb = flight_b->Propose(t.uv_left, t.uv_right).value().predicted_residual_mm;
  EXPECT_NEAR(pb / pa, 5.0, 1e-9);
  EXPECT_GT(pa, 0.3);  // a 10 cm baseline at ~0.8 m: range noise near a millimetre
  EXPECT_LT(pa, 3.0);
}

// RMS of the predicted residual over RMS of the true miss, over the test rows.
double PredictedOverAchieved(const VgmAlgorithm& algorithm, const testing::SimulatedData& data) {
  double predicted = 0, achieved = 0;
  for (size_t i = 0; i < data.dataset.test.size(); ++i) {
    const Sample& t = data.dataset.test[i];
    const Proposal p = algorithm.Propose(t.uv_left, t.uv_right).value();
    predicted += p.predicted_residual_mm * p.predicted_residual_mm;
    const double miss = 1000 * (data.truth.Settle(p.CommandApproaching(t.approach)).p_Rover -
                                data.dataset_truth.p_test_Rover[i])
                                   .norm();
    achieved += miss * miss;
  }
  return std::sqrt(predicted / achieved);
}

TEST(PredictedResidual, JointIsCalibratedWhereItsModelHoldsTheErrors) {
  const auto data = testing::Simulate("camera,mount,joint_offsets,quantization,detection", 23);
  auto joint = MakeAlgorithm("joint").value();
  ASSERT_TRUE(joint->Fit(data.dataset.nominal, data.dataset.train, {}).ok());
  const double ratio = PredictedOverAchieved(*joint, data);
  EXPECT_GT(ratio, 0.67);
  EXPECT_LT(ratio, 1.5);
}

}  // namespace
}  // namespace vgm

namespace vgm {
namespace {

TEST(RobustScale, ComesFromTheResidualsNotTheStatedDetectorSigma) {
  // Arm errors alone: for HIPS (nominal arm) every residual carries them. They are what the
  // model cannot hold, not outliers: the loss must not discount the samples for it.
  const auto data = testing::Simulate("joint_offsets,link_lengths,droop,backlash,detection", 24);
  for (const char* name : {"dhtune", "hips", "joint"}) {
    SCOPED_TRACE(name);
    auto algorithm = MakeAlgorithm(name).value();
    ASSERT_TRUE(algorithm->Fit(data.dataset.nominal, data.dataset.train, {}).ok());
    const FitReport& r = algorithm->report();
    EXPECT_LE(r.downweighted.size(), 5u);  // at most 10 % of 50 rows with no outlier among them
    EXPECT_GE(r.downweighted_reasons.size(), r.downweighted.size());
    EXPECT_GE(r.robust_scale_px, 0.1);  // never below the stated sigma
    EXPECT_FALSE(r.robust_scale_source.empty());
  }
  auto hips = MakeAlgorithm("hips").value();
  ASSERT_TRUE(hips->Fit(data.dataset.nominal, data.dataset.train, {}).ok());
  // The arm's errors are well above the detector's 0.1 px: the scale follows them.
  EXPECT_GT(hips->report().robust_scale_px, 0.2);
  EXPECT_NE(hips->report().robust_scale_source.find("spread"), std::string::npos);
  // With the stated sigma as the scale (as before), most rows would have been discounted.
  FitOptions stated;
  stated.robust_scale_px = 0.1;
  ASSERT_TRUE(hips->Fit(data.dataset.nominal, data.dataset.train, stated).ok());
  EXPECT_GT(hips->report().downweighted.size(), 10u);
}

TEST(RobustScale, OneDetectionOff20PxMovesNoMethodMoreThan10Percent) {
  const auto data = testing::Simulate("all", 25);
  auto corrupted = data;
  corrupted.dataset.train[11].uv_right += Eigen::Vector2d(12.0, -16.0);  // 20 px
  for (const std::string& name : CandidateAlgorithms()) {
    if (name == "flight") continue;  // learns nothing
    SCOPED_TRACE(name);
    const double clean = Mean(EvaluateOn(data, {name}), name, true);
    const double dirty = Mean(EvaluateOn(corrupted, {name}), name, true);
    EXPECT_LE(std::abs(dirty - clean), 0.10 * clean) << clean << " -> " << dirty;
    auto algorithm = MakeAlgorithm(name).value();
    ASSERT_TRUE(algorithm->Fit(corrupted.dataset.nominal, corrupted.dataset.train, {}).ok());
    const auto& down = algorithm->report().downweighted;
    EXPECT_NE(std::find(down.begin(), down.end(), 11), down.end());
  }
}

TEST(Fits, RefuseASolveThatDidNotConverge) {
  const auto data = testing::Simulate("all", 26);
  FitOptions options;
  options.max_iterations = 1;  // far from the minimum after one step
  for (const char* name : {"hips", "dhtune", "joint"}) {
    SCOPED_TRACE(name);
    auto algorithm = MakeAlgorithm(name).value();
    const Status status = algorithm->Fit(data.dataset.nominal, data.dataset.train, options);
    ASSERT_FALSE(status.ok());
    EXPECT_EQ(status.code(), StatusCode::kNoSolution);
    EXPECT_NE(status.message().find("did not converge"), std::string::npos) << status.message();
    // The same fit with the default iteration budget converges.
    EXPECT_TRUE(algorithm->Fit(data.dataset.nominal, data.dataset.train, {}).ok());
  }
}

TEST(JointReprojection, JacobianMatchesCentralDifferencesOnEveryArmAndLens) {
  // joint's Jacobian is formed by the chain rule (the tool point, then each projection): held
  // to central differences on arms of 5, 6 and 7 joints with CAHVOR and CAHVORE lenses, away
  // from the nominal (perturbed cameras and arm, compliance, backlash on either side).
  std::mt19937 rng(7);
  std::normal_distribution<double> unit;
  for (const char* testbed : {"testbed", "offset6", "redundant7", "wide"}) {
    SCOPED_TRACE(testbed);
    const std::string dir = testing::SourcePath(std::string("data/") + testbed);
    const NominalSystem nominal = ReadNominalSystem(dir).value();
    const int n = nominal.arm.NumJoints();
    const std::vector<Eigen::Vector3d> grid = ReadGrid(dir + "/grid.json").value();
    std::vector<std::vector<double>> blocks(5);
    for (int k = 0; k < 2; ++k) {
      double m[kMaxCameraParams];
      (k == 0 ? nominal.left : nominal.right).ToParams(m);
      blocks[k].assign(m, m + internal::kJointCameraBlock);
    }
    blocks[2] = ArmToParams(nominal.arm);
    blocks[3].resize(n);
    blocks[4].resize(n);
    for (auto& block : blocks) {
      for (double& x : block) x += 1e-3 * unit(rng) * std::max(1.0, std::abs(x));
    }
    for (int g = 0; g < 6; ++g) {
      SCOPED_TRACE(g);
      Sample sample;
      const DhChain chain(nominal.arm);
      sample.q = chain.SolvePosition(grid[7 * g % grid.size()], chain.MidRange()).value().q;
      sample.approach = Eigen::VectorXd::NullaryExpr(n, [&] { return unit(rng) > 0 ? 1.0 : -1.0; });
      sample.uv_left = Eigen::Vector2d(400 + 50 * unit(rng), 300 + 50 * unit(rng));
      sample.uv_right = sample.uv_left;
      const std::unique_ptr<ceres::CostFunction> cost(
          internal::CreateJointReprojection(nominal, sample, 0.5));
      std::vector<const double*> params;
      for (const auto& block : blocks) params.push_back(block.data());
      std::vector<std::vector<double>> jacobians(5);
      std::vector<double*> jacobian_ptrs;
      for (int b = 0; b < 5; ++b) {
        jacobians[b].resize(4 * blocks[b].size());
        jacobian_ptrs.push_back(jacobians[b].data());
      }
      double residual[4];
      ASSERT_TRUE(cost->Evaluate(params.data(), residual, jacobian_ptrs.data()));
      double value_only[4];
      ASSERT_TRUE(cost->Evaluate(params.data(), value_only, nullptr));
      for (int r = 0; r < 4; ++r) EXPECT_NEAR(residual[r], value_only[r], 1e-9);
      for (int b = 0; b < 5; ++b) {
        for (size_t i = 0; i < blocks[b].size(); ++i) {
          std::vector<std::vector<double>> moved = blocks;
          const double h = 1e-6 * std::max(1.0, std::abs(blocks[b][i]));
          double plus[4], minus[4];
          std::vector<const double*> at;
          moved[b][i] = blocks[b][i] + h;
          for (const auto& block : moved) at.push_back(block.data());
          ASSERT_TRUE(cost->Evaluate(at.data(), plus, nullptr));
          moved[b][i] = blocks[b][i] - h;
          ASSERT_TRUE(cost->Evaluate(at.data(), minus, nullptr));
          for (int r = 0; r < 4; ++r) {
            const double numeric = (plus[r] - minus[r]) / (2 * h);
            const double analytic = jacobians[b][r * blocks[b].size() + i];
            EXPECT_NEAR(analytic, numeric, 1e-6 * std::max(1.0, std::abs(numeric)))
                << "block " << b << " parameter " << i << " residual " << r;
          }
        }
      }
    }
  }
}

TEST(PredictedResidual, CalibratedByCrossValidationForEveryAlgorithm) {
  const auto data = testing::Simulate("all", 27);
  for (const std::string& name : CandidateAlgorithms()) {
    SCOPED_TRACE(name);
    auto algorithm = MakeAlgorithm(name).value();
    ASSERT_TRUE(algorithm->Fit(data.dataset.nominal, data.dataset.train, {}).ok());
    EXPECT_NE(algorithm->report().prediction_scale_source.find("cross-validation"),
              std::string::npos);
    const double ratio = PredictedOverAchieved(*algorithm, data);
    EXPECT_GT(ratio, 0.67);
    EXPECT_LT(ratio, 1.5);
  }
}

TEST(OnlineForms, NeverGetWorseStepAfterStep) {
  const auto data = testing::Simulate("all", 28);
  OnlineOptions options;
  options.sizes = {50};
  options.targets = 20;  // the mean of 20 misses: steps compare within its noise
  options.algorithms = {"hips", "epec", "dhtune", "epec-interp", "joint"};
  const OnlineEvaluation online = EvaluateOnline(data.dataset, data.dataset_truth, options).value();
  for (const std::string& name : options.algorithms) {
    SCOPED_TRACE(name);
    const OnlineTrace& trace = online.traces.at(name)[0];
    const std::vector<double> steps = trace.MeanPerIteration();
    ASSERT_EQ(steps.size(), 4u);
    for (size_t k = 1; k < steps.size(); ++k) {
      // The standard error of the mean change between two steps over the targets.
      double mean = 0, ss = 0;
      const size_t n = trace.true_mm[k].size();
      for (size_t t = 0; t < n; ++t) mean += (trace.true_mm[k][t] - trace.true_mm[k - 1][t]) / n;
      for (size_t t = 0; t < n; ++t) {
        const double d = trace.true_mm[k][t] - trace.true_mm[k - 1][t] - mean;
        ss += d * d;
      }
      const double se = std::sqrt(ss / (n - 1) / n);
      EXPECT_LE(steps[k], steps[k - 1] + 2 * se) << "step " << k + 1;
    }
  }
}

TEST(OnlineOracle, WithoutTrajectoryErrorsEveryStepMissesTheSame) {
  // The oracle commands the same pose at every step: only the execution's trajectory errors can
  // change its miss from one step to the next.
  const auto steady = testing::Simulate("camera,mount,joint_offsets,quantization,detection", 29);
  OnlineOptions options;
  options.sizes = {10};
  options.targets = 10;
  options.algorithms = {"epec"};
  const OnlineTrace oracle =
      EvaluateOnline(steady.dataset, steady.dataset_truth, options).value().oracle;
  ASSERT_EQ(oracle.true_mm.size(), 4u);
  for (size_t k = 1; k < 4; ++k) EXPECT_EQ(oracle.true_mm[k], oracle.true_mm[0]) << k;

  const auto all = testing::Simulate("all", 29);
  const OnlineTrace moved = EvaluateOnline(all.dataset, all.dataset_truth, options).value().oracle;
  bool differs = false;
  for (size_t k = 1; k < 4; ++k) differs = differs || moved.true_mm[k] != moved.true_mm[0];
  EXPECT_TRUE(differs) << "40 executions with 10 % trajectory errors and none seen";
}

TEST(OnlineForms, AfterTwoStepsWithinOneAndAHalfTimesThatStepsFloor) {
  const auto data = testing::Simulate("all", 30);
  OnlineOptions options;
  options.sizes = {50};
  options.targets = 20;
  options.algorithms = {"hips", "epec", "dhtune", "epec-interp", "joint"};
  const OnlineEvaluation online = EvaluateOnline(data.dataset, data.dataset_truth, options).value();
  const double floor = online.oracle.MeanPerIteration()[2];
  for (const std::string& name : options.algorithms) {
    EXPECT_LE(online.traces.at(name)[0].MeanPerIteration()[2], 1.5 * floor) << name;
  }
}

TEST(FitReport, GivesEachTrainingRowItsResidualWhoseRmsIsTheFits) {
  auto data = testing::Simulate("all", 31);
  data.dataset.train.resize(30);
  data.dataset.train[4].uv_left += Eigen::Vector2d(20.0, 0.0);  // a grossly wrong detection
  for (const std::string& name : CandidateAlgorithms()) {
    SCOPED_TRACE(name);
    auto algorithm = MakeAlgorithm(name).value();
    ASSERT_TRUE(algorithm->Fit(data.dataset.nominal, data.dataset.train, {}).ok());
    const FitReport& report = algorithm->report();
    const std::vector<double>& each = report.sample_residuals;
    ASSERT_EQ(each.size(), data.dataset.train.size());
    // The wrong row is the worst fitted, by far (px: its reprojection; mm: its vector's miss).
    const auto worst = std::max_element(each.begin(), each.end()) - each.begin();
    if (name != "flight") EXPECT_EQ(worst, 4);
    if (report.residual_unit == "px") {
      double sum = 0;
      for (double r : each) sum += r * r;
      EXPECT_NEAR(std::sqrt(sum / static_cast<double>(each.size())), report.residual_after,
                  1e-9 * report.residual_after);
    } else {
      // EPEC's after is over the rows it kept: the RMS of the others' residuals.
      double sum = 0;
      int kept = 0;
      for (size_t i = 0; i < each.size(); ++i) {
        const auto& down = report.downweighted;
        if (std::find(down.begin(), down.end(), static_cast<int>(i)) != down.end()) continue;
        sum += each[i] * each[i];
        ++kept;
      }
      EXPECT_NEAR(std::sqrt(sum / kept), report.residual_after, 1e-9 * report.residual_after);
    }
  }
}

TEST(OnlineHips, CorrectsWhatItsCamerasCannotHoldFromTheOnlinePoses) {
  // Arm-side errors only: no camera model holds them, so static HIPS sits well above the floor;
  // the refit model's own mismatch at the online poses brings the command to it.
  const auto data =
      testing::Simulate("joint_offsets,link_lengths,twists,quantization,detection", 32);
  OnlineOptions options;
  options.sizes = {50};
  options.targets = 10;
  options.algorithms = {"hips"};
  const OnlineEvaluation online = EvaluateOnline(data.dataset, data.dataset_truth, options).value();
  const std::vector<double> floor = online.oracle.MeanPerIteration();
  const std::vector<double> steps = online.traces.at("hips")[0].MeanPerIteration();
  EXPECT_GT(steps[0], 1.5 * floor[0]) << "static HIPS is expected above the floor here";
  EXPECT_LT(steps[2], 1.25 * floor[2]);
}

TEST(OnlineForms, CorrectOnlyWhatNeighbouringMissesShare) {
  // joint holds every error drawn here: its cross-validated misses are noise, which no online
  // correction can learn. HIPS cannot hold an arm's errors: its misses vary smoothly and
  // neighbours share them.
  const auto held = testing::Simulate("camera,mount,joint_offsets,quantization,detection", 23);
  auto joint = MakeAlgorithm("joint").value();
  ASSERT_TRUE(joint->Fit(held.dataset.nominal, held.dataset.train, {}).ok());
  ASSERT_EQ(joint->report().shared_miss, 0.0);
  const auto arm =
      testing::Simulate("joint_offsets,link_lengths,twists,quantization,detection", 32);
  auto hips = MakeAlgorithm("hips").value();
  ASSERT_TRUE(hips->Fit(arm.dataset.nominal, arm.dataset.train, {}).ok());
  EXPECT_GT(hips->report().shared_miss, 0.4);

  // With nothing shared the online samples are training rows like the others: the online
  // proposal is the refit's with them added, and it carries no correction.
  const Sample& target = held.dataset.test[3];
  const std::vector<Sample> online = {target};
  std::vector<Sample> rows = held.dataset.train;
  rows.push_back(target);
  FitOptions refit_options;
  refit_options.prediction_folds = 0;
  auto refit = MakeAlgorithm("joint").value();
  ASSERT_TRUE(refit->Fit(held.dataset.nominal, rows, refit_options).ok());
  const Proposal a = joint->ProposeOnline(target.uv_left, target.uv_right, online).value();
  const Proposal b = refit->Propose(target.uv_left, target.uv_right).value();
  EXPECT_LT((a.p_command_Rover - b.p_command_Rover).norm(), 1e-9);
}

}  // namespace
}  // namespace vgm
