#include "vgm/sim/simulated_truth.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "science_fixtures.h"
#include "vgm/camera/model_io.h"
#include "vgm/camera/projection.h"
#include "vgm/io/text.h"

namespace vgm {
namespace {

TEST(ErrorSources, ParsesAllNoneAndLists) {
  EXPECT_EQ(ErrorSources::Parse("all").value().ToString(),
            "camera,mount,joint_offsets,link_lengths,twists,base,droop,backlash,quantization,"
            "trajectory,detection");
  EXPECT_EQ(ErrorSources::Parse("none").value().ToString(), "none");
  const ErrorSources some = ErrorSources::Parse("droop, camera").value();
  EXPECT_TRUE(some.droop && some.camera && !some.mount);
  const auto bad = ErrorSources::Parse("camera,gremlins");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("unknown error source 'gremlins'"), std::string::npos);
}

TEST(SimulatedTruth, WithoutErrorsIsTheNominalSystem) {
  const NominalSystem nominal = testing::TestbedSystem();
  const SimulatedTruth truth =
      SimulatedTruth::Draw(nominal, ErrorSources::Parse("none").value(), 3);
  const DhChain chain(nominal.arm);
  std::mt19937_64 rng(1);
  Eigen::VectorXd q(5);
  q << 0.1, 1.2, -2.0, 0.1, 1.0;
  const Execution e = truth.Execute(q, rng);
  EXPECT_EQ(e.q_reported, q);
  EXPECT_LE((e.p_Rover - chain.ToolPosition(q)).norm(), 1e-15);
  const Sample s = truth.Observe(e, rng, 0).value();
  EXPECT_LE((s.uv_left - ProjectToPixel(nominal.left, e.p_Rover).value()).norm(), 1e-12);
}

TEST(SimulatedTruth, IsDeterministicForASeedAndDiffersAcrossSeeds) {
  const auto a = testing::Simulate("all", 5);
  const auto b = testing::Simulate("all", 5);
  const auto c = testing::Simulate("all", 6);
  EXPECT_EQ(FormatSamples(a.collection.train, 5), FormatSamples(b.collection.train, 5));
  EXPECT_NE(FormatSamples(a.collection.train, 5), FormatSamples(c.collection.train, 5));
  EXPECT_EQ(a.collection.train.size(), 50u);
  EXPECT_EQ(a.collection.test.size(), 49u);
}

TEST(SimulatedTruth, SwitchingASourceLeavesTheOthersUnchanged) {
  const NominalSystem nominal = testing::TestbedSystem();
  const auto all = SimulatedTruth::Draw(nominal, ErrorSources::Parse("all").value(), 9);
  const auto mount_only =
      SimulatedTruth::Draw(nominal, ErrorSources::Parse("joint_offsets").value(), 9);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(all.truth().arm.joints[i].theta_offset,
              mount_only.truth().arm.joints[i].theta_offset);
  }
  EXPECT_EQ(mount_only.truth().left.c, nominal.left.c);
}

TEST(SimulatedTruth, HasErrorsOfTheStatedSizes) {
  const NominalSystem nominal = testing::TestbedSystem();
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const auto truth = SimulatedTruth::Draw(nominal, ErrorSources::Parse("all").value(), seed);
    for (int i = 0; i < 5; ++i) {
      const double offset =
          std::abs(truth.truth().arm.joints[i].theta_offset - nominal.arm.joints[i].theta_offset);
      EXPECT_GE(offset, 0.3 * M_PI / 180 - 1e-12);
      EXPECT_LE(offset, 0.6 * M_PI / 180 + 1e-12);
    }
    // The pair moved mostly together: the baseline changes far less than each camera.
    const Eigen::Vector3d base_nominal = nominal.right.c - nominal.left.c;
    const Eigen::Vector3d base_true = truth.truth().right.c - truth.truth().left.c;
    EXPECT_LT((base_true - base_nominal).norm(), 0.001);
    EXPECT_GT((truth.truth().left.c - nominal.left.c).norm(), 0.001);
  }
}

TEST(SimulatedTruth, DetectionIsQuantisedToATenthOfAPixel) {
  const auto data = testing::Simulate("all", 2);
  for (const Sample& s : data.collection.train) {
    for (double x : {s.uv_left.x(), s.uv_left.y(), s.uv_right.x(), s.uv_right.y()}) {
      EXPECT_NEAR(x * 10, std::round(x * 10), 1e-6);
    }
  }
}

TEST(SimulatedTruth, SolveTrueInvertsTheSettledArm) {
  const auto data = testing::Simulate("all", 4);
  const Eigen::Vector3d target(0.87, -0.1, 0.07);
  const DhChain chain(data.truth.nominal().arm);
  const auto q = data.truth.SolveTrue(target, chain.MidRange());
  ASSERT_TRUE(q.ok()) << q.status().message();
  EXPECT_LE((data.truth.Settle(*q).p_Rover - target).norm(), 1e-8);
}

TEST(SimulatedTruth, WritesAndReadsBack) {
  const auto data = testing::Simulate("all", 7);
  const std::string dir = ::testing::TempDir() + "/vgm_truth_rw";
  std::filesystem::create_directories(dir);
  const NominalSystem& nominal = data.truth.nominal();
  ASSERT_TRUE(WriteFile(dir + "/arm.json", FormatArmModel(nominal.arm)));
  ASSERT_TRUE(WriteCameraModel(nominal.left, dir + "/left.cahvore").ok());
  ASSERT_TRUE(WriteCameraModel(nominal.right, dir + "/right.cahvore").ok());
  ASSERT_TRUE(data.truth.Write(dir + "/truth").ok());
  const auto again = SimulatedTruth::Read(dir);
  ASSERT_TRUE(again.ok()) << again.status().message();
  Eigen::VectorXd q(5);
  q << 0.1, 1.2, -2.0, 0.1, 1.0;
  EXPECT_LE((again->Settle(q).p_Rover - data.truth.Settle(q).p_Rover).norm(), 1e-12);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace vgm
