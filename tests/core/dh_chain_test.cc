#include "vgm/arm/dh_chain.h"

#include <gtest/gtest.h>

#include <random>

#include "test_models.h"
#include "vgm/io/text.h"

namespace vgm {
namespace {

ArmModel TestbedArm() { return ReadArmModel(testing::SourcePath("data/testbed/arm.json")).value(); }

// A random arm of n joints with link sizes of an instrument arm (0.05 to 0.4 m).
ArmModel RandomArm(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> length(0.05, 0.4), offset(-0.1, 0.1);
  ArmModel arm;
  arm.name = "random" + std::to_string(n);
  arm.base_xyz = {0.5, -0.1, -0.2};
  arm.base_rpy = {0.1, -0.2, 0.3};
  const double alphas[] = {M_PI / 2, 0, 0, -M_PI / 2, M_PI / 2, -M_PI / 2, M_PI / 2};
  for (int i = 0; i < n; ++i) {
    DhJoint j;
    j.name = "j" + std::to_string(i + 1);
    j.a = i == 0 ? 0.06 : length(rng) * (i < 3 ? 1.0 : 0.3);
    j.alpha = alphas[i] + offset(rng);
    j.d = offset(rng);
    j.theta_offset = offset(rng);
    j.min = -2.5;
    j.max = 2.5;
    arm.joints.push_back(j);
  }
  arm.p_LastTool = {0.02, 0.01, 0.12};
  return arm;
}

// Forward kinematics composed from elementary transforms, independently of DhChain.
Eigen::Vector3d ReferenceFk(const ArmModel& arm, const Eigen::VectorXd& q) {
  Eigen::Affine3d x = Eigen::Translation3d(arm.base_xyz) *
                      Eigen::AngleAxisd(arm.base_rpy[2], Eigen::Vector3d::UnitZ()) *
                      Eigen::AngleAxisd(arm.base_rpy[1], Eigen::Vector3d::UnitY()) *
                      Eigen::AngleAxisd(arm.base_rpy[0], Eigen::Vector3d::UnitX());
  for (int i = 0; i < arm.NumJoints(); ++i) {
    const DhJoint& j = arm.joints[i];
    x = x * Eigen::AngleAxisd(q[i] + j.theta_offset, Eigen::Vector3d::UnitZ()) *
        Eigen::Translation3d(0, 0, j.d) * Eigen::Translation3d(j.a, 0, 0) *
        Eigen::AngleAxisd(j.alpha, Eigen::Vector3d::UnitX());
  }
  return x * arm.p_LastTool;
}

Eigen::VectorXd RandomPose(const ArmModel& arm, std::mt19937& rng) {
  Eigen::VectorXd q(arm.NumJoints());
  for (int i = 0; i < arm.NumJoints(); ++i) {
    q[i] = std::uniform_real_distribution<double>(arm.joints[i].min, arm.joints[i].max)(rng);
  }
  return q;
}

TEST(DhChainFk, MatchesElementaryTransformsForFourToSevenJoints) {
  std::mt19937 rng(1);
  for (int n = kMinJoints; n <= kMaxJoints; ++n) {
    const ArmModel arm = RandomArm(n, 100 + n);
    const DhChain chain(arm);
    for (int k = 0; k < 50; ++k) {
      const Eigen::VectorXd q = RandomPose(arm, rng);
      EXPECT_LE((chain.ToolPosition(q) - ReferenceFk(arm, q)).norm(), 1e-14);
    }
  }
}

TEST(DhChainFk, PlanarArmIsTheSumOfItsLinks) {
  ArmModel arm;
  for (double a : {0.3, 0.2, 0.1, 0.05}) arm.joints.push_back({"j", a, 0, 0, 0, -3, 3});
  const DhChain chain(arm);
  Eigen::VectorXd q(4);
  q << 0.3, -0.5, 0.2, 1.0;
  Eigen::Vector3d expected = Eigen::Vector3d::Zero();
  double angle = 0;
  for (int i = 0; i < 4; ++i) {
    angle += q[i];
    expected += arm.joints[i].a * Eigen::Vector3d(std::cos(angle), std::sin(angle), 0);
  }
  EXPECT_LE((chain.ToolPosition(q) - expected).norm(), 1e-15);
}

TEST(DhChainFk, JacobianMatchesFiniteDifferences) {
  std::mt19937 rng(2);
  for (int n = kMinJoints; n <= kMaxJoints; ++n) {
    const ArmModel arm = RandomArm(n, 200 + n);
    const DhChain chain(arm);
    const Eigen::VectorXd q = RandomPose(arm, rng);
    const Eigen::Matrix3Xd jacobian = chain.ToolJacobian(q);
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd plus = q, minus = q;
      plus[i] += 1e-6;
      minus[i] -= 1e-6;
      const Eigen::Vector3d fd = (chain.ToolPosition(plus) - chain.ToolPosition(minus)) / 2e-6;
      EXPECT_LE((jacobian.col(i) - fd).norm(), 1e-9) << "joint " << i;
    }
  }
}

TEST(DhChainIk, ReachesEveryTestbedGridTargetWithinLimits) {
  const DhChain chain(TestbedArm());
  int reached = 0;
  for (double x : {0.75, 0.81, 0.87, 0.93, 0.99}) {
    for (double y : {-0.22, -0.16, -0.10, -0.04, 0.02}) {
      for (double z : {-0.05, 0.01, 0.07, 0.13}) {
        const Eigen::Vector3d target(x, y, z);
        const auto solution = chain.SolvePosition(target, chain.MidRange());
        ASSERT_TRUE(solution.ok()) << solution.status().message();
        EXPECT_LE((chain.ToolPosition(solution->q) - target).norm(), 1e-7);
        EXPECT_TRUE(chain.model().CheckLimits(solution->q).ok());
        ++reached;
      }
    }
  }
  EXPECT_EQ(reached, 100);
}

TEST(DhChainIk, IsDeterministic) {
  const DhChain chain(TestbedArm());
  const Eigen::Vector3d target(0.87, -0.1, 0.07);
  const auto a = chain.SolvePosition(target, chain.MidRange());
  const auto b = chain.SolvePosition(target, chain.MidRange());
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->q, b->q);
}

TEST(DhChainIk, FkOfIkIsIdentityForFourToSevenJoints) {
  std::mt19937 rng(3);
  for (int n = kMinJoints; n <= kMaxJoints; ++n) {
    SCOPED_TRACE(n);
    const ArmModel arm = RandomArm(n, 300 + n);
    const DhChain chain(arm);
    for (int k = 0; k < 30; ++k) {
      const Eigen::Vector3d target = chain.ToolPosition(RandomPose(arm, rng));
      const auto solution = chain.SolvePosition(target, RandomPose(arm, rng));
      ASSERT_TRUE(solution.ok()) << solution.status().message();
      EXPECT_LE((chain.ToolPosition(solution->q) - target).norm(), 1e-7);
      EXPECT_TRUE(arm.CheckLimits(solution->q).ok());
    }
  }
}

TEST(DhChainIk, PrefersTheReferencePose) {
  const DhChain chain(TestbedArm());
  std::mt19937 rng(4);
  for (int k = 0; k < 20; ++k) {
    Eigen::VectorXd q0 = RandomPose(chain.model(), rng) * 0.5;
    // A target the reference itself reaches comes back as the reference.
    const auto same = chain.SolvePosition(chain.ToolPosition(q0), q0);
    ASSERT_TRUE(same.ok());
    EXPECT_LE((same->q - q0).norm(), 1e-9);
    // For a target reached by a nearby pose, the answer is no farther from the reference.
    Eigen::VectorXd q1 = q0;
    q1[1] += 0.05;
    q1[2] -= 0.05;
    const auto near = chain.SolvePosition(chain.ToolPosition(q1), q0);
    ASSERT_TRUE(near.ok());
    EXPECT_LE((near->q - q0).norm(), (q1 - q0).norm() + 1e-9);
  }
}

TEST(DhChainIk, ReportsOutOfReach) {
  const DhChain chain(TestbedArm());
  const auto far = chain.SolvePosition({3.0, 0.0, 0.0}, chain.MidRange());
  ASSERT_FALSE(far.ok());
  EXPECT_EQ(far.status().code(), StatusCode::kNoSolution);
  EXPECT_NE(far.status().message().find("out of reach"), std::string::npos);
}

TEST(DhChainIk, RespectsTightJointLimits) {
  ArmModel arm = TestbedArm();
  arm.joints[2].min = -0.5;  // an elbow that cannot fold enough for near targets
  arm.joints[2].max = 0.5;
  const DhChain chain(arm);
  const auto solution = chain.SolvePosition({0.75, -0.22, -0.05}, chain.MidRange());
  ASSERT_FALSE(solution.ok());
  EXPECT_EQ(solution.status().code(), StatusCode::kNoSolution);
}

TEST(DhChainIk, RejectsABadReferencePose) {
  const DhChain chain(TestbedArm());
  Eigen::VectorXd q = chain.MidRange();
  q[0] = 5.0;
  const auto out = chain.SolvePosition({0.8, -0.1, 0.0}, q);
  ASSERT_FALSE(out.ok());
  EXPECT_EQ(out.status().code(), StatusCode::kInvalidInput);
  EXPECT_NE(out.status().message().find("joint 1 (shoulder_azimuth) = 5 rad is outside its limits"),
            std::string::npos)
      << out.status().message();
  const auto wrong_size = chain.SolvePosition({0.8, -0.1, 0.0}, Eigen::VectorXd::Zero(3));
  EXPECT_EQ(wrong_size.status().code(), StatusCode::kInvalidInput);
}

// ---- arm.json ----------------------------------------------------------------------------------

void ExpectRejected(const std::string& text, const std::string& needle) {
  const auto arm = ParseArmModel(text, "arm.json");
  ASSERT_FALSE(arm.ok()) << "accepted; expected " << needle;
  EXPECT_EQ(arm.status().code(), StatusCode::kInvalidInput);
  EXPECT_NE(arm.status().message().find(needle), std::string::npos)
      << arm.status().message() << "\nexpected: " << needle;
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return text.replace(pos, from.size(), to);
}

TEST(ArmModelRead, ReadsTheTestbedArm) {
  const ArmModel arm = TestbedArm();
  EXPECT_EQ(arm.name, "mer-idd-spirit");
  ASSERT_EQ(arm.NumJoints(), 5);
  EXPECT_EQ(arm.joints[1].name, "shoulder_elevation");
  EXPECT_DOUBLE_EQ(arm.joints[1].a, 0.352648);
  EXPECT_DOUBLE_EQ(arm.p_LastTool.z(), -0.128124);
  EXPECT_FALSE(arm.tool_normal.has_value());
}

TEST(ArmModelRead, RoundTripsThroughTheWriter) {
  const ArmModel arm = TestbedArm();
  const auto again = ParseArmModel(FormatArmModel(arm), "written.json");
  ASSERT_TRUE(again.ok()) << again.status().message();
  EXPECT_EQ(FormatArmModel(*again), FormatArmModel(arm));
}

TEST(ArmModelRead, RejectsMalformedFilesNamingTheField) {
  const std::string good = FormatArmModel(TestbedArm());
  ExpectRejected("{ not json", "arm.json: not valid JSON");
  ExpectRejected("[1, 2]", "the top level must be an object");
  ExpectRejected(Replace(good, "\"a\": 0.352648", "\"a\": \"long\""),
                 "field 'joints[1].a': expected a number");
  ExpectRejected(Replace(good, "\"alpha\": 0.0,", ""), "field 'joints[1].alpha': missing");
  ExpectRejected(Replace(good, "\"min\": -1.6", "\"min\": 1.6"), "field 'joints[0]': min (1.6)");
  ExpectRejected(Replace(good, "standard-dh", "modified-dh"), "field 'convention'");
  ExpectRejected(Replace(good, "\"length\": \"m\"", "\"length\": \"mm\""), "units.length");
  ExpectRejected(Replace(good, "\"tool\": {", "\"tool\": {\"normal\": [0, 0, 2],"),
                 "field 'tool.normal': not a unit vector");
  ExpectRejected(Replace(good, "\"rpy\": [", "\"rpy\": [7, "),
                 "field 'base.rpy': expected an array of 3 numbers");
  ArmModel three = TestbedArm();
  three.joints.resize(3);
  ExpectRejected(FormatArmModel(three), "field 'joints': an arm has 4 to 7 joints, got 3");
  ArmModel eight = TestbedArm();
  eight.joints.resize(8, eight.joints[0]);
  ExpectRejected(FormatArmModel(eight), "got 8");
}

// Found by tests/fuzz (fuzz_arm_model): a number beyond a double's range made the JSON parser throw
// out_of_range, which nothing caught.
TEST(ArmModelRead, ANumberBeyondADoublesRangeIsAnErrorNotACrash) {
  const auto arm = ParseArmModel("777777767e7777777", "arm.json");
  ASSERT_FALSE(arm.ok());
  EXPECT_NE(arm.status().message().find("arm.json: not valid JSON"), std::string::npos)
      << arm.status().message();
  EXPECT_FALSE(ParseArmModel(R"({"name": "x", "joints": [{"a": 1e999}]})", "arm.json").ok());
}

TEST(ArmModelRead, NamesTheFileItCannotRead) {
  const auto arm = ReadArmModel("/nonexistent/arm.json");
  ASSERT_FALSE(arm.ok());
  EXPECT_NE(arm.status().message().find("/nonexistent/arm.json"), std::string::npos);
}

}  // namespace
}  // namespace vgm

#include <ceres/jet.h>

#include "vgm/arm/dh_template.h"

namespace vgm {
namespace {

TEST(DhTemplate, MatchesDhChainForFourToSevenJoints) {
  std::mt19937 rng(9);
  for (int n = kMinJoints; n <= kMaxJoints; ++n) {
    const ArmModel arm = RandomArm(n, 400 + n);
    const DhChain chain(arm);
    const std::vector<double> params = ArmToParams(arm);
    ASSERT_EQ(static_cast<int>(params.size()), NumArmParams(n));
    for (int k = 0; k < 20; ++k) {
      const Eigen::VectorXd q = RandomPose(arm, rng);
      Eigen::Vector3d p;
      DhToolPosition(n, params.data(), q.data(), p.data());
      EXPECT_LE((p - chain.ToolPosition(q)).norm(), 1e-14);
    }
    const ArmModel again = ArmFromParams(arm, params.data());
    EXPECT_EQ(FormatArmModel(again), FormatArmModel(arm));
  }
}

}  // namespace
}  // namespace vgm

namespace vgm {
namespace {

TEST(DhTemplate, ForwardMatchesDhChainWithAxes) {
  std::mt19937 rng(10);
  for (int n = kMinJoints; n <= kMaxJoints; ++n) {
    const ArmModel arm = RandomArm(n, 500 + n);
    const DhChain chain(arm);
    const std::vector<double> params = ArmToParams(arm);
    const Eigen::VectorXd q = RandomPose(arm, rng);
    double axes[3 * kMaxJoints], origins[3 * kMaxJoints];
    Eigen::Vector3d p;
    DhForward(n, params.data(), q.data(), axes, origins, p.data());
    EXPECT_LE((p - chain.ToolPosition(q)).norm(), 1e-14);
    // The axes and origins give the geometric Jacobian.
    const Eigen::Matrix3Xd jacobian = chain.ToolJacobian(q);
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d z(axes + 3 * i), o(origins + 3 * i);
      EXPECT_LE((z.cross(p - o) - jacobian.col(i)).norm(), 1e-14);
    }
    // Zero compliance is the rigid arm.
    const std::vector<double> none(static_cast<size_t>(n), 0.0);
    const double g[3] = {0, 0, 1};
    Eigen::Vector3d rigid;
    DhToolPositionCompliant(n, params.data(), none.data(), q.data(), g, rigid.data());
    EXPECT_LE((rigid - p).norm(), 1e-15);
  }
}

}  // namespace
}  // namespace vgm

namespace vgm {
namespace {

// The analytic derivatives against Jets through the templated arithmetic, which they must equal
// to rounding: a compliance far above any arm's (so its terms show) and a gravity off every axis.
TEST(DhTemplate, CompliantJacobianMatchesJetsForFourToSevenJoints) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> compliance_rad_per_m(-0.3, 0.3);
  const double g[3] = {0.3, -0.2, 0.93};
  for (int n = kMinJoints; n <= kMaxJoints; ++n) {
    const ArmModel arm = RandomArm(n, 700 + n);
    const std::vector<double> params = ArmToParams(arm);
    const int num_params = NumArmParams(n);
    for (int trial = 0; trial < 5; ++trial) {
      const Eigen::VectorXd q = RandomPose(arm, rng);
      std::vector<double> compliance(static_cast<size_t>(n));
      for (double& c : compliance) c = compliance_rad_per_m(rng);
      constexpr int kMaxDerivatives = NumArmParams(kMaxJoints) + 2 * kMaxJoints;
      using Jet = ceres::Jet<double, kMaxDerivatives>;
      Jet params_jet[NumArmParams(kMaxJoints)], compliance_jet[kMaxJoints], q_jet[kMaxJoints];
      for (int j = 0; j < num_params; ++j) params_jet[j] = Jet(params[j], j);
      for (int i = 0; i < n; ++i) {
        compliance_jet[i] = Jet(compliance[i], num_params + i);
        q_jet[i] = Jet(q[i], num_params + n + i);
      }
      Jet p_jet[3];
      DhToolPositionCompliant(n, params_jet, compliance_jet, q_jet, g, p_jet);

      Eigen::Vector3d p;
      Eigen::Matrix3Xd dp_dparams(3, num_params), dp_dcompliance(3, n), dp_dq(3, n);
      DhToolPositionCompliantJacobian(n, params.data(), compliance.data(), q.data(), g, p.data(),
                                      dp_dparams.data(), dp_dcompliance.data(), dp_dq.data());
      Eigen::Matrix3Xd expected(3, num_params + 2 * n), got(3, num_params + 2 * n);
      for (int r = 0; r < 3; ++r) {
        EXPECT_NEAR(p[r], p_jet[r].a, 1e-15);
        expected.row(r) = p_jet[r].v.head(num_params + 2 * n).transpose();
      }
      got << dp_dparams, dp_dcompliance, dp_dq;
      EXPECT_LE((got - expected).cwiseAbs().maxCoeff(), 1e-13 * (1.0 + expected.norm()))
          << n << " joints, trial " << trial << "\nanalytic\n"
          << got << "\nJets\n"
          << expected;
    }
  }
}

}  // namespace
}  // namespace vgm
