#include "vgm/sim/simulated_truth.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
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
  ASSERT_TRUE(WriteNominalSystem(nominal, dir).ok());
  ASSERT_TRUE(data.truth.Write(dir + "/truth").ok());
  const auto again = SimulatedTruth::Read(dir);
  ASSERT_TRUE(again.ok()) << again.status().message();
  Eigen::VectorXd q(5);
  q << 0.1, 1.2, -2.0, 0.1, 1.0;
  EXPECT_LE((again->Settle(q).p_Rover - data.truth.Settle(q).p_Rover).norm(), 1e-12);
  std::filesystem::remove_all(dir);
}

TEST(ErrorForms, ParsesTheFormsAndRefusesOthersByName) {
  EXPECT_EQ(ErrorForms::Parse("default").value().ToString(),
            "droop=joint,backlash=deadband,scale=1");
  const ErrorForms f =
      ErrorForms::Parse(
          "droop=payload, backlash=hysteresis,thermal,bar_flex,detection_bias,scale=2")
          .value();
  EXPECT_EQ(f.ToString(),
            "droop=payload,backlash=hysteresis,thermal,bar_flex,detection_bias,scale=2");
  EXPECT_EQ(ErrorForms::Parse(f.ToString()).value().ToString(), f.ToString());
  auto refused = [](const std::string& text, const std::string& needle) {
    const auto parsed = ErrorForms::Parse(text);
    ASSERT_FALSE(parsed.ok()) << text;
    EXPECT_NE(parsed.status().message().find(needle), std::string::npos)
        << parsed.status().message();
  };
  refused("droop=rubber", "droop=rubber is not one of joint|payload|bending");
  refused("scale=0", "scale=0 is not a number in (0, 4]");
  refused("scale=5", "(0, 4]");
  refused("scale=2x", "(0, 4]");
  refused("gremlins", "unknown error form 'gremlins'");
  refused("thermal=1", "unknown error form 'thermal=1'");
}

// The pose of the fiducial for each form of one effect, all else equal.
Execution SettleWith(const std::string& forms, const std::string& errors, uint64_t seed,
                     const Eigen::VectorXd& q) {
  const auto truth = SimulatedTruth::Draw(testing::TestbedSystem(), *ErrorSources::Parse(errors),
                                          seed, *ErrorForms::Parse(forms));
  return truth.Settle(q);
}

TEST(ErrorForms, EachDroopFormDeflectsDifferentlyAndBendingMovesNoJoint) {
  Eigen::VectorXd q(5);
  q << 0.1, 1.2, -2.0, 0.1, 1.0;
  const Execution rigid = SettleWith("default", "none", 3, q);
  const Execution joint = SettleWith("droop=joint", "droop", 3, q);
  const Execution payload = SettleWith("droop=payload", "droop", 3, q);
  const Execution bending = SettleWith("droop=bending", "droop", 3, q);
  // Each form sags the tool by a fraction of a millimetre to a few millimetres...
  for (const Execution* e : {&joint, &payload, &bending}) {
    const double sag_mm = 1000 * (e->p_Rover - rigid.p_Rover).norm();
    EXPECT_GT(sag_mm, 0.01);
    EXPECT_LT(sag_mm, 5.0);
  }
  // ... in different ways: bending deflects no joint, along gravity (+z) only.
  EXPECT_EQ(bending.q_link, rigid.q_link);
  const Eigen::Vector3d sag = bending.p_Rover - rigid.p_Rover;
  EXPECT_GT(sag.z(), 0);
  EXPECT_LT(sag.head<2>().norm(), 1e-12);
  EXPECT_GT((payload.q_link - joint.q_link).norm(), 1e-5);
}

TEST(ErrorForms, HysteresisLagsMoreAfterALongerTravel) {
  const auto truth =
      SimulatedTruth::Draw(testing::TestbedSystem(), *ErrorSources::Parse("backlash"), 3,
                           *ErrorForms::Parse("backlash=hysteresis"));
  const Eigen::VectorXd stow = truth.stow();
  Eigen::VectorXd near = stow, far = stow;
  near[1] += 0.1;
  far[1] += 1.0;
  const double lag_near = near[1] - truth.Settle(near).q_link[1];
  const double lag_far = far[1] - truth.Settle(far).q_link[1];
  EXPECT_GT(lag_near, 0);  // the link lags on the side it was driven from
  EXPECT_NEAR(lag_far - lag_near, 0.9 * 0.002, 1e-12);  // wind-up per radian travelled
}

TEST(ErrorForms, ThermalFlexAndScaleChangeTheTruthsGeometry) {
  const NominalSystem nominal = testing::TestbedSystem();
  const auto sources = *ErrorSources::Parse("link_lengths,mount");
  const auto plain = SimulatedTruth::Draw(nominal, sources, 8);
  const auto warm = SimulatedTruth::Draw(nominal, sources, 8, *ErrorForms::Parse("thermal"));
  const double ratio = warm.truth().arm.joints[1].a / plain.truth().arm.joints[1].a;
  EXPECT_GT(std::abs(ratio - 1), 2.3e-5 * 40 - 1e-9);  // 40 to 80 K of aluminium
  EXPECT_LT(std::abs(ratio - 1), 2.3e-5 * 80 + 1e-9);
  const auto flexed = SimulatedTruth::Draw(nominal, sources, 8, *ErrorForms::Parse("bar_flex"));
  const double toe_rad =
      std::acos(std::clamp(plain.truth().left.a.dot(flexed.truth().left.a), -1.0, 1.0));
  EXPECT_GT(toe_rad, 0.05 * 3.14159265358979 / 180 - 1e-9);
  EXPECT_LT(toe_rad, 0.15 * 3.14159265358979 / 180 + 1e-9);
  // scale=2 doubles every perturbation: the link length changes double.
  const auto twice = SimulatedTruth::Draw(nominal, sources, 8, *ErrorForms::Parse("scale=2"));
  const double da = plain.truth().arm.joints[1].a - nominal.arm.joints[1].a;
  EXPECT_NEAR(twice.truth().arm.joints[1].a - nominal.arm.joints[1].a, 2 * da, 1e-12);
}

TEST(ErrorForms, DetectionBiasIsSmallAndFollowsThePlatesTilt) {
  const NominalSystem nominal = testing::TestbedSystem();
  const auto plain = SimulatedTruth::Draw(nominal, *ErrorSources::Parse("detection"), 4);
  const auto biased = SimulatedTruth::Draw(nominal, *ErrorSources::Parse("detection"), 4,
                                           *ErrorForms::Parse("detection_bias"));
  Eigen::VectorXd q(5);
  q << 0.1, 1.2, -2.0, 0.1, 1.0;
  std::mt19937_64 a(1), b(1);
  const Sample s0 = plain.Observe(plain.Settle(q), a, 0).value();
  const Sample s1 = biased.Observe(biased.Settle(q), b, 0).value();
  const double shift = (s1.uv_left - s0.uv_left).norm();
  EXPECT_LE(shift, 0.05 + 0.1 + 1e-9);  // at most the bias, and one quantum of rounding
  EXPECT_GT((s1.uv_left - s0.uv_left).norm() + (s1.uv_right - s0.uv_right).norm(), 0.0);
}

TEST(ErrorForms, WrittenAndReadBackWithTheTruth) {
  const NominalSystem nominal = testing::TestbedSystem();
  const auto truth =
      SimulatedTruth::Draw(nominal, *ErrorSources::Parse("all"), 7,
                           *ErrorForms::Parse("droop=payload,backlash=hysteresis,detection_bias"));
  const std::string dir = ::testing::TempDir() + "/vgm_truth_forms";
  std::filesystem::create_directories(dir);
  ASSERT_TRUE(WriteNominalSystem(nominal, dir).ok());
  ASSERT_TRUE(truth.Write(dir + "/truth").ok());
  const auto again = SimulatedTruth::Read(dir);
  ASSERT_TRUE(again.ok()) << again.status().message();
  EXPECT_EQ(again->parameters().forms.ToString(), truth.parameters().forms.ToString());
  Eigen::VectorXd q(5);
  q << 0.1, 1.2, -2.0, 0.1, 1.0;
  EXPECT_LE((again->Settle(q).p_Rover - truth.Settle(q).p_Rover).norm(), 1e-12);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace vgm
