// Integration: the real vgm-testbed and vgm-roverd processes on loopback with ephemeral ports,
// driven through RoverService as the ground would, checked against the testbed's truth.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>

#include "grpc/health/v1/health.grpc.pb.h"
#include "support/rover_harness.h"
#include "support/tcp_relay.h"
#include "vgm/arm/dh_chain.h"
#include "vgm/camera/projection.h"
#include "vgm/imaging/detect.h"
#include "vgm/imaging/fiducial.h"
#include "vgm/imaging/image.h"
#include "vgm/io/dataset.h"
#include "vgm/plan/plan_signing.h"
#include "vgm/rover/fault_protection.h"
#include "vgm/sim/simulated_truth.h"
#include "vgm/v1/rover.grpc.pb.h"
#include "vgm/v1/testbed.grpc.pb.h"

namespace vgm {
namespace {

using nlohmann::json;
using testing::ChildProcess;
using testing::Downlinked;
using testing::Field;
using testing::NowMs;
using testing::RoverHarness;
using testing::TestbedOptions;

constexpr uint64_t kSeed = 5;  // the harness's default testbed seed

class RoverDaemonTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::path(::testing::TempDir()) /
           ("vgm_rover_" + std::string(info->name()) + "_" + std::to_string(getpid()));
    harness_ = std::make_unique<RoverHarness>(dir_);
    nominal_ = harness_->nominal();
    keys_ = harness_->keys();
  }

  void TearDown() override {
    if (HasFailure()) {
      std::cerr << "--- vgm-roverd log\n"
                << harness_->roverd().Log() << "--- vgm-testbed log\n"
                << harness_->testbed().Log();
    }
    harness_.reset();
  }

  void StartTestbed(const TestbedOptions& options = {}) {
    const std::string error = harness_->StartTestbed(options);
    ASSERT_TRUE(error.empty()) << error;
  }
  json Config() const { return harness_->Config(); }
  void StartRoverd(const json& config) {
    const std::string error = harness_->StartRoverd(config);
    ASSERT_TRUE(error.empty()) << error;
  }
  void StartAll(const TestbedOptions& options = {}) {
    ASSERT_NO_FATAL_FAILURE(StartTestbed(options));
    ASSERT_NO_FATAL_FAILURE(StartRoverd(Config()));
  }

  v1::TestbedTruth Truth() { return harness_->Truth(); }
  v1::RoverStatus GetStatus() {
    std::string error;
    v1::RoverStatus status = harness_->GetStatus(&error);
    EXPECT_TRUE(error.empty()) << error;
    return status;
  }
  void AdvanceSol() {
    const grpc::Status status = harness_->AdvanceSol();
    ASSERT_TRUE(status.ok()) << status.error_message();
  }
  static v1::PlanBody Body(uint64_t sequence, int64_t sol) {
    return RoverHarness::Body(sequence, sol);
  }
  static v1::PlanBody WithMove(v1::PlanBody body, const Eigen::VectorXd& q, bool capture) {
    return RoverHarness::WithMove(std::move(body), q, capture);
  }
  static v1::PlanBody WithSweep(v1::PlanBody body, const std::vector<Eigen::VectorXd>& poses) {
    return RoverHarness::WithSweep(std::move(body), poses);
  }
  v1::PlanRecord Uplink(const v1::SignedPlan& plan) { return harness_->Uplink(plan); }
  v1::PlanRecord Uplink(const v1::PlanBody& body) { return harness_->Uplink(body); }
  v1::PlanRecord WaitFinal(uint64_t sequence, int timeout_ms) {
    return harness_->WaitFinal(sequence, timeout_ms);
  }
  Downlinked Downlink(uint64_t after_cursor = 0) {
    Downlinked down = harness_->Downlink(after_cursor);
    EXPECT_TRUE(down.error.empty()) << down.error;
    return down;
  }

  // tests/rover/independent_controller.py in place of vgm-testbed's controller.
  void StartIndependentController(const std::string& camera_address,
                                  const std::vector<std::string>& options = {}) {
    std::vector<std::string> command = {
        "/usr/bin/python3", std::string(VGM_SOURCE_DIR) + "/tests/rover/independent_controller.py"};
    command.insert(command.end(), options.begin(), options.end());
    ASSERT_TRUE(controller_.Start(command, (dir_ / "controller.log").string()));
    const auto line = controller_.ReadLine(20000);
    ASSERT_TRUE(line.has_value()) << controller_.Log();
    harness_->set_controller(std::stoi(Field(*line, "port")), camera_address);
  }
  // Waits (up to 20 s) for the testbed's arm to start moving, then pulls its cable for
  // duration_ms.
  void DropLinkOnceMoving(int duration_ms) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (Truth().state() != 1 && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_EQ(Truth().state(), 1u) << "the arm never started moving";
    grpc::ClientContext context;
    v1::DropLinkRequest request;
    request.set_duration_ms(duration_ms);
    v1::DropLinkReply reply;
    ASSERT_TRUE(harness_->testbed_stub().DropLink(&context, request, &reply).ok());
  }
  // Stops vgm-roverd (SIGSTOP) once the arm moves, for duration_ms, then lets it run on.
  void StallDaemonOnceMoving(int duration_ms) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (Truth().state() != 1 && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_EQ(Truth().state(), 1u) << "the arm never started moving";
    harness_->roverd().Signal(SIGSTOP);
    std::this_thread::sleep_for(std::chrono::milliseconds(duration_ms));
    harness_->roverd().Signal(SIGCONT);
  }
  // The made-up poses of the independent-controller tests are not placed clear of the testbed's
  // rover body and ground.
  json ConfigWithoutVolumes() const {
    json config = Config();
    config["fault_protection"].erase("keep_out");
    config["fault_protection"].erase("ground_z");
    return config;
  }

  // Joint angles that present the plate to the cameras at a grid-like target, from stow.
  Eigen::VectorXd Presenting(const Eigen::Vector3d& p_Rover) const {
    const DhChain chain(nominal_.arm);
    const Eigen::Vector3d cameras = 0.5 * (nominal_.left.c + nominal_.right.c);
    auto q = SolvePresenting(chain, p_Rover, cameras, chain.MidRange());
    EXPECT_TRUE(q.ok()) << q.status().message();
    return q.ok() ? *q : chain.MidRange();
  }

  std::filesystem::path dir_;
  std::unique_ptr<RoverHarness> harness_;
  ChildProcess controller_;
  NominalSystem nominal_;
  KeyPair keys_;
};

// The fiducial in the downlinked images lies where the true cameras see the true arm.
void ExpectImagesShowTruth(const std::string& left_png, const std::string& right_png,
                           const SimulatedTruth& truth, const Eigen::Vector3d& p_true_Rover) {
  const std::string pngs[2] = {left_png, right_png};
  const CameraModel* cameras[2] = {&truth.truth().left, &truth.truth().right};
  for (int k = 0; k < 2; ++k) {
    auto image = DecodePng(pngs[k], k == 0 ? "left" : "right");
    ASSERT_TRUE(image.ok()) << image.status().message();
    auto uv_true = ProjectToPixel(*cameras[k], p_true_Rover);
    ASSERT_TRUE(uv_true.ok());
    auto detection = DetectFiducial(*image, {.near = *uv_true, .radius_px = 40});
    ASSERT_TRUE(detection.ok()) << detection.status().message();
    EXPECT_LT((detection->uv - *uv_true).norm(), 0.5) << "camera " << k;
  }
}

TEST_F(RoverDaemonTest, CalibrationSweepThenSingleMove) {
  ASSERT_NO_FATAL_FAILURE(StartAll());
  {  // grpc.health.v1: rover.db takes writes
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
    grpc::health::v1::HealthCheckResponse health;
    ASSERT_TRUE(
        grpc::health::v1::Health::NewStub(
            grpc::CreateChannel(harness_->rover_address(), grpc::InsecureChannelCredentials()))
            ->Check(&context, {}, &health)
            .ok());
    EXPECT_EQ(health.status(), grpc::health::v1::HealthCheckResponse::SERVING);
  }
  const SimulatedTruth truth = SimulatedTruth::Draw(nominal_, *ErrorSources::Parse("all"), kSeed);
  std::vector<Eigen::VectorXd> sweep;
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(0.81, -0.16, 0.01), Eigen::Vector3d(0.87, -0.10, 0.01),
        Eigen::Vector3d(0.93, -0.04, 0.07), Eigen::Vector3d(0.87, -0.16, 0.07)}) {
    sweep.push_back(Presenting(p));
  }
  const v1::PlanRecord queued = Uplink(WithSweep(Body(1, 1), sweep));
  ASSERT_EQ(queued.state(), v1::PLAN_STATE_PENDING) << queued.reason();
  const v1::PlanRecord swept = WaitFinal(1, 60000);
  ASSERT_EQ(swept.state(), v1::PLAN_STATE_EXECUTED) << swept.reason();
  EXPECT_EQ(swept.poses_done(), 4);

  const v1::TestbedTruth after_sweep = Truth();
  EXPECT_EQ(after_sweep.moves_started(), 4u);
  Downlinked first = Downlink();
  ASSERT_EQ(first.readings.size(), 4u);
  ASSERT_EQ(first.outcomes[1].size(), 1u);
  EXPECT_EQ(first.outcomes[1][0].state(), v1::PLAN_STATE_EXECUTED);
  for (int i = 0; i < 4; ++i) {
    const v1::JointReading& reading = first.readings[i];
    EXPECT_EQ(reading.pose_index(), i);
    const Eigen::Map<const Eigen::VectorXd> q(reading.q_measured().q_rad().data(), 5);
    // Encoder readings: the command plus at most a trajectory error and an encoder step.
    EXPECT_LT((q - sweep[i]).cwiseAbs().maxCoeff(), truth.parameters().trajectory_error_max_rad +
                                                        truth.parameters().encoder_step_rad + 1e-6);
    EXPECT_TRUE(first.images.count({1, i, "left"}) && first.images.count({1, i, "right"}));
  }
  // Each reading says which way the move drove each joint: the way the testbed's servos went
  // (where the move is larger than a trajectory error, which can turn a servo's last motion).
  const double turnable =
      truth.parameters().trajectory_error_max_rad + truth.parameters().encoder_step_rad;
  for (int i = 0; i < 4; ++i) ASSERT_EQ(first.readings[i].approach_size(), 5) << i;
  int compared = 0;
  for (int j = 0; j < 5; ++j) {
    if (std::abs(sweep[3][j] - sweep[2][j]) <= turnable) continue;
    EXPECT_EQ(first.readings[3].approach(j), sweep[3][j] > sweep[2][j] ? 1 : -1) << j;
    EXPECT_EQ(first.readings[3].approach(j), after_sweep.approach(j)) << j;
    ++compared;
  }
  EXPECT_GT(compared, 0) << "no joint moved far enough between the last two poses";
  // The last reading is the testbed's encoder now; the last images show its true tool position.
  for (int j = 0; j < 5; ++j) {
    EXPECT_NEAR(first.readings[3].q_measured().q_rad(j), after_sweep.q_motor_rad(j),
                truth.parameters().encoder_step_rad);
  }
  const Eigen::Vector3d p_true(after_sweep.tool_x(), after_sweep.tool_y(), after_sweep.tool_z());
  ExpectImagesShowTruth(first.images[{1, 3, "left"}], first.images[{1, 3, "right"}], truth, p_true);

  // Next sol: one move with capture.
  ASSERT_NO_FATAL_FAILURE(AdvanceSol());
  const Eigen::VectorXd target = Presenting({0.90, -0.13, 0.04});
  ASSERT_EQ(Uplink(WithMove(Body(2, 2), target, true)).state(), v1::PLAN_STATE_PENDING);
  const v1::PlanRecord moved = WaitFinal(2, 30000);
  ASSERT_EQ(moved.state(), v1::PLAN_STATE_EXECUTED) << moved.reason();
  const v1::TestbedTruth after_move = Truth();
  EXPECT_EQ(after_move.moves_started(), 5u);
  const Downlinked second = Downlink(first.last_cursor);
  ASSERT_EQ(second.readings.size(), 1u);
  ASSERT_EQ(second.readings[0].approach_size(), 5);
  for (int j = 0; j < 5; ++j) {
    if (std::abs(target[j] - sweep[3][j]) <= turnable) continue;
    EXPECT_EQ(second.readings[0].approach(j), after_move.approach(j)) << j;
  }
  EXPECT_EQ(second.outcomes.size(), 1u);
  EXPECT_EQ(second.images.size(), 2u);
  const Eigen::Vector3d p_moved(after_move.tool_x(), after_move.tool_y(), after_move.tool_z());
  // The true tool lands near the nominal target: within the flight standard's ~2 cm.
  EXPECT_LT((p_moved - DhChain(nominal_.arm).ToolPosition(target)).norm(), 0.03);
  ExpectImagesShowTruth(second.images.at({2, 0, "left"}), second.images.at({2, 0, "right"}), truth,
                        p_moved);
}

// A move that asks for the sides its joints end from: a joint that would arrive from the other
// side first goes past its target and comes back, so backlash leaves the links where a model
// with backlash aimed them, whatever the arm did before.
TEST_F(RoverDaemonTest, MoveEndsFromTheSidesThePlanAsksFor) {
  ASSERT_NO_FATAL_FAILURE(StartAll());
  const Eigen::VectorXd first = Presenting({0.87, -0.10, 0.04});
  ASSERT_EQ(Uplink(WithMove(Body(1, 1), first, false)).state(), v1::PLAN_STATE_PENDING);
  ASSERT_EQ(WaitFinal(1, 30000).state(), v1::PLAN_STATE_EXECUTED);
  ASSERT_NO_FATAL_FAILURE(AdvanceSol());
  const v1::TestbedTruth before = Truth();
  // The second move: joints 1-3 asked to end from the side opposite to the way the move runs,
  // joint 4 the way it runs, joint 5 either.
  const Eigen::VectorXd second = Presenting({0.90, -0.16, 0.07});
  v1::PlanBody body = WithMove(Body(2, 2), second, false);
  std::vector<int> asked(5);
  for (int j = 0; j < 5; ++j) {
    const int way = second[j] > first[j] ? 1 : -1;
    asked[j] = j < 3 ? -way : j == 3 ? way : 0;
    body.mutable_move()->add_approach(asked[j]);
  }
  ASSERT_EQ(Uplink(body).state(), v1::PLAN_STATE_PENDING);
  const v1::PlanRecord moved = WaitFinal(2, 30000);
  ASSERT_EQ(moved.state(), v1::PLAN_STATE_EXECUTED) << moved.reason();
  const v1::TestbedTruth after = Truth();
  EXPECT_EQ(after.moves_started(), before.moves_started() + 2) << "past the target, then back";
  const Downlinked down = Downlink();
  ASSERT_FALSE(down.readings.empty());
  const v1::JointReading& reading = down.readings.back();
  ASSERT_EQ(reading.approach_size(), 5);
  const SimulatedTruth truth = SimulatedTruth::Draw(nominal_, *ErrorSources::Parse("all"), kSeed);
  for (int j = 0; j < 5; ++j) {
    if (asked[j] == 0) continue;
    EXPECT_EQ(reading.approach(j), asked[j]) << "joint " << j + 1;
    // The overshoot (0.02 rad by default) is far larger than a trajectory error: the servo's
    // last motion is the side asked for.
    EXPECT_EQ(after.approach(j), asked[j]) << "joint " << j + 1;
    EXPECT_NEAR(reading.q_measured().q_rad(j), second[j],
                truth.parameters().trajectory_error_max_rad + truth.parameters().encoder_step_rad);
  }
}

// Every off-nominal plan: rejected with its reason, and the testbed saw no write at all.
class RejectedPlanTest : public RoverDaemonTest {
 protected:
  // Checks that depend on where the arm is happen when the plan is due, not at uplink.
  void ExpectRejectedWithoutWrites(v1::PlanRecord record, const std::string& reason) {
    if (record.state() == v1::PLAN_STATE_PENDING) record = WaitFinal(record.sequence(), 10000);
    EXPECT_EQ(record.state(), v1::PLAN_STATE_REJECTED);
    EXPECT_NE(record.reason().find(reason), std::string::npos) << record.reason();
    std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the executor had its chance
    const v1::TestbedTruth truth = Truth();
    EXPECT_EQ(truth.modbus_writes(), 0u);
    EXPECT_EQ(truth.moves_started(), 0u);
  }
  Eigen::VectorXd Target() const { return Presenting({0.87, -0.10, 0.04}); }
};

TEST_F(RejectedPlanTest, Unsigned) {
  ASSERT_NO_FATAL_FAILURE(StartAll());
  v1::SignedPlan plan;
  plan.set_body(WithMove(Body(1, 1), Target(), false).SerializeAsString());
  const v1::UplinkReply reply = harness_->UplinkReply(plan);
  EXPECT_EQ(reply.refusal(), v1::UPLINK_REFUSAL_UNVERIFIED);
  ExpectRejectedWithoutWrites(reply.plan(), "unsigned");
}

TEST_F(RejectedPlanTest, Tampered) {
  ASSERT_NO_FATAL_FAILURE(StartAll());
  v1::SignedPlan plan = SignPlan(WithMove(Body(1, 1), Target(), false), keys_.secret_key);
  v1::PlanBody body;
  ASSERT_TRUE(body.ParseFromString(plan.body()));
  body.mutable_move()->mutable_target()->set_q_rad(1, body.move().target().q_rad(1) + 0.1);
  plan.set_body(body.SerializeAsString());
  ExpectRejectedWithoutWrites(Uplink(plan), "bad signature");
}

TEST_F(RejectedPlanTest, SignedByAnotherKey) {
  ASSERT_NO_FATAL_FAILURE(StartAll());
  ExpectRejectedWithoutWrites(
      Uplink(SignPlan(WithMove(Body(1, 1), Target(), false), GenerateKeyPair().secret_key)),
      "bad signature");
}

TEST_F(RejectedPlanTest, WrongSol) {
  ASSERT_NO_FATAL_FAILURE(StartAll());
  const v1::UplinkReply reply =
      harness_->UplinkReply(SignPlan(WithMove(Body(1, 0), Target(), false), keys_.secret_key));
  EXPECT_EQ(reply.refusal(), v1::UPLINK_REFUSAL_WRONG_SOL);
  ExpectRejectedWithoutWrites(reply.plan(), "wrong sol");
}

TEST_F(RejectedPlanTest, Expired) {
  ASSERT_NO_FATAL_FAILURE(StartAll());
  v1::PlanBody body = WithMove(Body(1, 1), Target(), false);
  body.set_expires_unix_ms(NowMs() - 1000);
  ExpectRejectedWithoutWrites(Uplink(body), "expired");
}

TEST_F(RejectedPlanTest, JointLimit) {
  ASSERT_NO_FATAL_FAILURE(StartAll());
  Eigen::VectorXd q = Target();
  q[1] = nominal_.arm.joints[1].max + 0.05;
  ExpectRejectedWithoutWrites(Uplink(WithMove(Body(1, 1), q, false)), "outside its limits");
}

TEST_F(RejectedPlanTest, ApproachSidesThatAreNotSidesOrLeaveTheLimits) {
  ASSERT_NO_FATAL_FAILURE(StartAll());
  v1::PlanBody two = WithMove(Body(1, 1), Target(), false);
  for (int side : {1, 2, 0, 0, -1}) two.mutable_move()->add_approach(side);
  ExpectRejectedWithoutWrites(Uplink(two), "the move's approach 2 is 2, not -1, 0 or 1");
  v1::PlanBody short_one = WithMove(Body(2, 1), Target(), false);
  for (int side : {1, -1}) short_one.mutable_move()->add_approach(side);
  ExpectRejectedWithoutWrites(Uplink(short_one), "asks for 2 approach sides for 5 joints");
  // Ending from above 0.01 rad under the turret's upper limit takes it 0.01 rad past the limit.
  Eigen::VectorXd q = Target();
  q[4] = nominal_.arm.joints[4].max - 0.01;
  v1::PlanBody past = WithMove(Body(3, 1), q, false);
  for (int side : {0, 0, 0, 0, -1}) past.mutable_move()->add_approach(side);
  ExpectRejectedWithoutWrites(Uplink(past),
                              "motion.approach_overshoot_rad; pose 0 is past the target, pose 1 "
                              "the target): pose 0: joint 5");
}

TEST_F(RejectedPlanTest, JointStepTooLarge) {
  ASSERT_NO_FATAL_FAILURE(StartAll());
  Eigen::VectorXd far = DhChain(nominal_.arm).MidRange();
  far[2] = nominal_.arm.joints[2].max - 0.01;  // 2.89 rad from stow, limit 2.5
  ExpectRejectedWithoutWrites(Uplink(WithMove(Body(1, 1), far, false)), "rad limit");
}

TEST_F(RejectedPlanTest, PathThroughKeepOutBetweenLegalEnds) {
  ASSERT_NO_FATAL_FAILURE(StartTestbed());
  // Two legal poses; a box around where the tool passes halfway between them, in joint space.
  const DhChain chain(nominal_.arm);
  const Eigen::VectorXd stow = chain.MidRange();
  const Eigen::VectorXd target = Presenting({0.87, -0.10, 0.04});
  const Eigen::Vector3d p_mid = chain.ToolPosition(0.5 * (stow + target));
  json config = Config();
  config["fault_protection"]["keep_out"].push_back(
      {{"name", "test rock"},
       {"min", {p_mid.x() - 0.01, p_mid.y() - 0.01, p_mid.z() - 0.01}},
       {"max", {p_mid.x() + 0.01, p_mid.y() + 0.01, p_mid.z() + 0.01}}});
  // Both ends are clear of the box by far more than the link radius.
  for (const Eigen::VectorXd& q : {stow, target}) {
    for (const Eigen::Vector3d& p : chain.SkeletonPoints(q)) {
      EXPECT_GT((p - p_mid).cwiseAbs().maxCoeff(), 0.01 + 0.02 + 0.02);
    }
  }
  ASSERT_NO_FATAL_FAILURE(StartRoverd(config));
  ASSERT_EQ(Uplink(WithMove(Body(1, 1), target, false)).state(), v1::PLAN_STATE_PENDING);
  const v1::PlanRecord record = WaitFinal(1, 10000);
  ExpectRejectedWithoutWrites(record, "keep-out volume 'test rock'");
  EXPECT_NE(record.reason().find("on the way"), std::string::npos) << record.reason();
}

TEST_F(RoverDaemonTest, ReplayedPlanDoesNotMoveAgain) {
  ASSERT_NO_FATAL_FAILURE(StartAll());
  const v1::SignedPlan plan =
      SignPlan(WithMove(Body(1, 1), Presenting({0.87, -0.10, 0.04}), false), keys_.secret_key);
  ASSERT_EQ(Uplink(plan).state(), v1::PLAN_STATE_PENDING);
  ASSERT_EQ(WaitFinal(1, 30000).state(), v1::PLAN_STATE_EXECUTED);
  const uint64_t writes = Truth().modbus_writes();
  ASSERT_NO_FATAL_FAILURE(AdvanceSol());
  const v1::UplinkReply replay_reply = harness_->UplinkReply(plan);
  EXPECT_EQ(replay_reply.refusal(), v1::UPLINK_REFUSAL_REPLAY);
  const v1::PlanRecord& replay = replay_reply.plan();
  EXPECT_EQ(replay.state(), v1::PLAN_STATE_REJECTED);
  EXPECT_NE(replay.reason().find("replay"), std::string::npos) << replay.reason();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_EQ(Truth().modbus_writes(), writes);
  EXPECT_EQ(Truth().moves_started(), 1u);
  EXPECT_EQ(WaitFinal(1, 1000).state(), v1::PLAN_STATE_EXECUTED);  // the original is untouched
  // The plan's one outcome is still the only record under its sequence; the refusal is kept
  // under sequence 0.
  const Downlinked down = Downlink();
  ASSERT_EQ(down.outcomes.at(1).size(), 1u);
  EXPECT_EQ(down.outcomes.at(1)[0].state(), v1::PLAN_STATE_EXECUTED);
  ASSERT_EQ(down.outcomes.at(0).size(), 1u);
  EXPECT_NE(down.outcomes.at(0)[0].reason().find("replay: sequence 1"), std::string::npos);
}

TEST_F(RoverDaemonTest, SecondPlanInOneSolWaitsNotRuns) {
  ASSERT_NO_FATAL_FAILURE(StartAll());
  const Eigen::VectorXd q = Presenting({0.87, -0.10, 0.04});
  ASSERT_EQ(Uplink(WithMove(Body(1, 1), q, false)).state(), v1::PLAN_STATE_PENDING);
  ASSERT_EQ(WaitFinal(1, 30000).state(), v1::PLAN_STATE_EXECUTED);
  ASSERT_EQ(Uplink(WithMove(Body(2, 1), q, false)).state(), v1::PLAN_STATE_PENDING);
  const v1::PlanRecord second = WaitFinal(2, 5000);
  EXPECT_EQ(second.state(), v1::PLAN_STATE_REJECTED);
  EXPECT_NE(second.reason().find("at most one plan per sol"), std::string::npos) << second.reason();
  EXPECT_EQ(Truth().moves_started(), 1u);
}

TEST_F(RoverDaemonTest, LinkDropMidMoveStopsAndReports) {
  ASSERT_NO_FATAL_FAILURE(StartAll({.joint_speed = 0.2, .watchdog_ms = 300}));
  const Eigen::VectorXd target = Presenting({0.87, -0.10, 0.04});
  ASSERT_EQ(Uplink(WithMove(Body(1, 1), target, true)).state(), v1::PLAN_STATE_PENDING);
  // Once the motion has started, pull the cable for 3 s.
  ASSERT_NO_FATAL_FAILURE(DropLinkOnceMoving(3000));
  const v1::PlanRecord record = WaitFinal(1, 10000);
  EXPECT_EQ(record.state(), v1::PLAN_STATE_ABORTED);
  EXPECT_NE(record.reason().find("link lost"), std::string::npos) << record.reason();
  // The arm halted short of the target (the controller's watchdog: fault 4, estop) and stays.
  const v1::TestbedTruth halted = Truth();
  EXPECT_EQ(halted.state(), 3u);
  EXPECT_EQ(halted.fault(), 4u);
  Eigen::VectorXd q(5);
  for (int j = 0; j < 5; ++j) q[j] = halted.q_motor_rad(j);
  EXPECT_GT((q - target).cwiseAbs().maxCoeff(), 0.1);
  EXPECT_EQ(halted.moves_started(), 1u);
  std::this_thread::sleep_for(std::chrono::milliseconds(3500));  // the link is back
  const v1::TestbedTruth later = Truth();
  for (int j = 0; j < 5; ++j) EXPECT_EQ(later.q_motor_rad(j), halted.q_motor_rad(j));
  EXPECT_EQ(later.moves_started(), 1u);
  // The daemon reconnects and reports the controller's fault.
  const v1::RoverStatus status = GetStatus();
  EXPECT_EQ(status.controller_state(), "fault");
  EXPECT_NE(status.fault().find("estop"), std::string::npos) << status.fault();
  // No images of a pose never reached; the outcome is downlinked once.
  const Downlinked down = Downlink();
  EXPECT_TRUE(down.images.empty());
  EXPECT_EQ(down.outcomes.at(1).size(), 1u);

  // Recovery: the ground clears the fault (which moves nothing and does not use the sol), and
  // the next sol's move runs.
  v1::PlanBody clear = Body(2, 1);
  clear.mutable_clear_fault();
  ASSERT_EQ(Uplink(clear).state(), v1::PLAN_STATE_PENDING);
  const v1::PlanRecord cleared = WaitFinal(2, 10000);
  EXPECT_EQ(cleared.state(), v1::PLAN_STATE_EXECUTED) << cleared.reason();
  EXPECT_NE(cleared.reason().find("cleared: estop"), std::string::npos) << cleared.reason();
  EXPECT_EQ(Truth().state(), 0u);
  EXPECT_EQ(Truth().moves_started(), 1u);
  ASSERT_NO_FATAL_FAILURE(AdvanceSol());
  ASSERT_EQ(Uplink(WithMove(Body(3, 2), target, false)).state(), v1::PLAN_STATE_PENDING);
  EXPECT_EQ(WaitFinal(3, 30000).state(), v1::PLAN_STATE_EXECUTED);
}

// A controller without a comms watchdog keeps moving while the link is down: the daemon's stop
// goes out as soon as the link is back.
TEST_F(RoverDaemonTest, LinkDropWithoutAControllerWatchdogStopsTheArmOnceTheLinkIsBack) {
  ASSERT_NO_FATAL_FAILURE(StartAll({.joint_speed = 0.05, .watchdog_ms = 0}));
  const Eigen::VectorXd target = Presenting({0.75, -0.22, -0.05});
  ASSERT_EQ(Uplink(WithMove(Body(1, 1), target, false)).state(), v1::PLAN_STATE_PENDING);
  ASSERT_NO_FATAL_FAILURE(DropLinkOnceMoving(2500));
  const v1::PlanRecord record = WaitFinal(1, 10000);
  EXPECT_EQ(record.state(), v1::PLAN_STATE_ABORTED);
  EXPECT_NE(record.reason().find("link lost"), std::string::npos) << record.reason();
  std::this_thread::sleep_for(std::chrono::milliseconds(3500));  // the link is back
  const v1::TestbedTruth stopped = Truth();
  EXPECT_EQ(stopped.state(), 0u) << "the arm was not stopped once the link was back";
  Eigen::VectorXd q(5);
  for (int j = 0; j < 5; ++j) q[j] = stopped.q_motor_rad(j);
  EXPECT_GT((q - target).cwiseAbs().maxCoeff(), 0.05);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  for (int j = 0; j < 5; ++j) EXPECT_EQ(Truth().q_motor_rad(j), stopped.q_motor_rad(j));
  EXPECT_EQ(Truth().moves_started(), 1u);
}

// The daemon stalls mid-move (SIGSTOP, as a hung or starved process would): the controller's
// comms watchdog halts the arm, and the daemon, once it runs again, does not carry on with the
// plan: it aborts it saying its loop stalled and what the controller reports.
TEST_F(RoverDaemonTest, AStalledMotionLoopIsHaltedByTheControllerAndAbortsThePlan) {
  ASSERT_NO_FATAL_FAILURE(StartAll({.joint_speed = 0.2, .watchdog_ms = 300}));
  const Eigen::VectorXd target = Presenting({0.87, -0.10, 0.04});
  ASSERT_EQ(Uplink(WithMove(Body(1, 1), target, true)).state(), v1::PLAN_STATE_PENDING);
  ASSERT_NO_FATAL_FAILURE(StallDaemonOnceMoving(1500));
  const v1::PlanRecord record = WaitFinal(1, 10000);
  EXPECT_EQ(record.state(), v1::PLAN_STATE_ABORTED);
  EXPECT_NE(record.reason().find("the motion loop stalled for"), std::string::npos)
      << record.reason();
  EXPECT_NE(record.reason().find("fault estop"), std::string::npos) << record.reason();
  const v1::TestbedTruth halted = Truth();
  EXPECT_EQ(halted.fault(), 4u);  // the controller's watchdog, not the daemon, stopped it
  Eigen::VectorXd q(5);
  for (int j = 0; j < 5; ++j) q[j] = halted.q_motor_rad(j);
  EXPECT_GT((q - target).cwiseAbs().maxCoeff(), 0.1);
  EXPECT_EQ(halted.moves_started(), 1u);
  EXPECT_TRUE(Downlink().images.empty());  // no images of a pose never reached
}

// Without a comms watchdog the arm moves on while the daemon is stopped; once it runs again the
// daemon stops it where it is and aborts the plan, rather than taking the arrival as its own.
TEST_F(RoverDaemonTest, AStalledMotionLoopWithoutAControllerWatchdogStopsTheArmOnResuming) {
  ASSERT_NO_FATAL_FAILURE(StartAll({.joint_speed = 0.05, .watchdog_ms = 0}));
  const Eigen::VectorXd target = Presenting({0.75, -0.22, -0.05});
  ASSERT_EQ(Uplink(WithMove(Body(1, 1), target, false)).state(), v1::PLAN_STATE_PENDING);
  ASSERT_NO_FATAL_FAILURE(StallDaemonOnceMoving(1500));
  const v1::PlanRecord record = WaitFinal(1, 10000);
  EXPECT_EQ(record.state(), v1::PLAN_STATE_ABORTED);
  EXPECT_NE(record.reason().find("the motion loop stalled for"), std::string::npos)
      << record.reason();
  const v1::TestbedTruth stopped = Truth();
  EXPECT_EQ(stopped.state(), 0u) << "the arm was not stopped once the daemon ran again";
  Eigen::VectorXd q(5);
  for (int j = 0; j < 5; ++j) q[j] = stopped.q_motor_rad(j);
  EXPECT_GT((q - target).cwiseAbs().maxCoeff(), 0.05);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  for (int j = 0; j < 5; ++j) EXPECT_EQ(Truth().q_motor_rad(j), stopped.q_motor_rad(j));
  EXPECT_EQ(Truth().moves_started(), 1u);
}

// The arm goes unsupervised inside a status read as much as between two: here the link holds a
// read's reply for longer than motion.stall_ms (but within the response timeout), as a daemon
// stopped while its reply waits in the socket does. The gap is measured from one read's end to
// the next's, so the plan is aborted rather than carried on.
TEST_F(RoverDaemonTest, AStallInsideAStatusReadIsAStall) {
  ASSERT_NO_FATAL_FAILURE(StartTestbed({.joint_speed = 0.05, .watchdog_ms = 0}));
  testing::TcpRelay relay(harness_->modbus_port());
  json config = Config();
  config["modbus"]["port"] = relay.port();
  config["modbus"]["response_timeout_ms"] = 1000;
  config["motion"]["stall_ms"] = 200;
  ASSERT_NO_FATAL_FAILURE(StartRoverd(config));
  const Eigen::VectorXd target = Presenting({0.75, -0.22, -0.05});
  ASSERT_EQ(Uplink(WithMove(Body(1, 1), target, false)).state(), v1::PLAN_STATE_PENDING);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (Truth().state() != 1 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(Truth().state(), 1u) << "the arm never started moving";
  relay.Hold(500);  // polls run every 10 ms: one is in flight when the hold starts
  const v1::PlanRecord record = WaitFinal(1, 10000);
  EXPECT_EQ(record.state(), v1::PLAN_STATE_ABORTED);
  EXPECT_NE(record.reason().find("the motion loop stalled for"), std::string::npos)
      << record.reason();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const v1::TestbedTruth stopped = Truth();
  EXPECT_EQ(stopped.state(), 0u) << "the arm was not stopped";
  Eigen::VectorXd q(5);
  for (int j = 0; j < 5; ++j) q[j] = stopped.q_motor_rad(j);
  EXPECT_GT((q - target).cwiseAbs().maxCoeff(), 0.05);
}

TEST_F(RoverDaemonTest, KillDuringSweepThenRestartIsExactlyOnce) {
  ASSERT_NO_FATAL_FAILURE(StartAll({.joint_speed = 0.5, .watchdog_ms = 0}));
  std::vector<Eigen::VectorXd> sweep;
  for (double y : {-0.22, -0.16, -0.10, -0.04, 0.02, -0.04, -0.10, -0.16}) {
    sweep.push_back(Presenting({0.87, y, 0.04}));
  }
  ASSERT_EQ(Uplink(WithSweep(Body(1, 1), sweep)).state(), v1::PLAN_STATE_PENDING);
  ASSERT_EQ(Uplink(WithSweep(Body(2, 2), {sweep[0], sweep[1]})).state(), v1::PLAN_STATE_PENDING);
  // Kill -9 once two poses are done.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  int done = 0;
  while (done < 2 && std::chrono::steady_clock::now() < deadline) {
    const v1::RoverStatus status = GetStatus();
    for (const auto& plan : status.plans()) {
      if (plan.sequence() == 1) done = plan.poses_done();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_GE(done, 2);
  harness_->roverd().Kill(SIGKILL);
  const uint64_t moves_at_kill = Truth().moves_started();

  ASSERT_NO_FATAL_FAILURE(StartRoverd(Config()));
  const v1::PlanRecord interrupted = WaitFinal(1, 10000);
  EXPECT_EQ(interrupted.state(), v1::PLAN_STATE_ABORTED);
  EXPECT_NE(interrupted.reason().find("interrupted"), std::string::npos) << interrupted.reason();
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  const v1::TestbedTruth after = Truth();
  EXPECT_EQ(after.moves_started(), moves_at_kill) << "the interrupted sweep was resumed";
  EXPECT_NE(after.state(), 1u) << "the arm is still moving after the restart";
  EXPECT_EQ(WaitFinal(2, 100).state(), v1::PLAN_STATE_PENDING);

  // Downlink: exactly the poses that completed, each once, and one outcome.
  Downlinked down = Downlink();
  std::vector<int> poses;
  for (const auto& reading : down.readings) {
    if (reading.plan_sequence() == 1) poses.push_back(reading.pose_index());
  }
  ASSERT_EQ(static_cast<int>(poses.size()), interrupted.poses_done());
  for (size_t i = 0; i < poses.size(); ++i) EXPECT_EQ(poses[i], static_cast<int>(i));
  EXPECT_EQ(down.outcomes[1].size(), 1u);
  EXPECT_EQ(down.images.size(), 2 * poses.size());

  // The next sol runs the queued plan once.
  ASSERT_NO_FATAL_FAILURE(AdvanceSol());
  EXPECT_EQ(WaitFinal(2, 30000).state(), v1::PLAN_STATE_EXECUTED);
  EXPECT_EQ(Truth().moves_started(), moves_at_kill + 2);
  down = Downlink(down.last_cursor);
  EXPECT_EQ(down.outcomes.size(), 1u);
  EXPECT_EQ(down.outcomes[2].size(), 1u);
  EXPECT_EQ(down.readings.size(), 2u);
}

// A move asked to end from given sides goes past its pose first: killed on that first leg, the
// restarted daemon says the arm was on its way to the point past the pose, not to the pose.
TEST_F(RoverDaemonTest, KilledOnTheWayPastAMovesPoseTheOutcomeSaysSo) {
  ASSERT_NO_FATAL_FAILURE(StartAll({.joint_speed = 0.2, .watchdog_ms = 0}));
  const Eigen::VectorXd first = Presenting({0.87, -0.10, 0.04});
  ASSERT_EQ(Uplink(WithMove(Body(1, 1), first, false)).state(), v1::PLAN_STATE_PENDING);
  ASSERT_EQ(WaitFinal(1, 60000).state(), v1::PLAN_STATE_EXECUTED);
  ASSERT_NO_FATAL_FAILURE(AdvanceSol());
  const uint64_t moves_before = Truth().moves_started();
  // Every joint asked to end from the side opposite to the way the move runs: two legs.
  const Eigen::VectorXd second = Presenting({0.88, -0.12, 0.05});
  v1::PlanBody body = WithMove(Body(2, 2), second, false);
  for (int j = 0; j < 5; ++j) body.mutable_move()->add_approach(second[j] > first[j] ? -1 : 1);
  ASSERT_EQ(Uplink(body).state(), v1::PLAN_STATE_PENDING);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (Truth().moves_started() == moves_before && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_EQ(Truth().moves_started(), moves_before + 1);
  harness_->roverd().Kill(SIGKILL);
  ASSERT_NO_FATAL_FAILURE(StartRoverd(Config()));
  const v1::PlanRecord interrupted = WaitFinal(2, 10000);
  EXPECT_EQ(interrupted.state(), v1::PLAN_STATE_ABORTED);
  const std::string& why = interrupted.reason();
  EXPECT_NE(why.find("still moving to the point past pose 1 of 1 that its approach goes through "
                     "first and was halted short of it; pose 1 of 1 was not commanded"),
            std::string::npos)
      << why;
  EXPECT_EQ(Truth().moves_started(), moves_before + 1) << "the move was resumed";
}

// Fault injection: vgm-roverd killed (-9) at a random moment of a three-pose plan, VGM_FAULT_KILLS
// times (20 here; deploy/fault_injection.sh runs hundreds), each time in a new sol. After each
// restart, against the testbed's own count of motions started: no motion started twice (an
// interrupted plan is aborted, never resumed), every completed pose downlinked exactly once and
// in order, and every plan with exactly one outcome.
TEST_F(RoverDaemonTest, KilledAtRandomMomentsNoMotionRepeatsAndEveryPlanHasOneOutcome) {
  const char* env = std::getenv("VGM_FAULT_KILLS");
  const int kills = env != nullptr ? std::atoi(env) : 20;
  ASSERT_GT(kills, 0);
  // Slow enough that a kill lands mid-move as often as between moves.
  ASSERT_NO_FATAL_FAILURE(StartAll({.joint_speed = 2.0, .watchdog_ms = 0}));
  const std::vector<Eigen::VectorXd> sweep = {Presenting({0.87, -0.16, 0.04}),
                                              Presenting({0.87, -0.04, 0.04}),
                                              Presenting({0.87, -0.16, 0.04})};
  std::mt19937 rng(20261217);
  std::uniform_int_distribution<int> delay_ms(0, 1000);
  uint64_t cursor = 0;
  int aborted = 0, executed = 0;
  std::map<std::string, int> interrupted_by;  // what the outcomes said of the last command
  for (int i = 1; i <= kills; ++i) {
    SCOPED_TRACE("kill " + std::to_string(i));
    const uint64_t moves_before = Truth().moves_started();
    const v1::PlanRecord accepted = Uplink(WithSweep(Body(static_cast<uint64_t>(i), i), sweep));
    ASSERT_EQ(accepted.state(), v1::PLAN_STATE_PENDING) << accepted.reason();
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms(rng)));
    harness_->roverd().Kill(SIGKILL);
    ASSERT_NO_FATAL_FAILURE(StartRoverd(Config()));
    const v1::PlanRecord final_state = WaitFinal(static_cast<uint64_t>(i), 30000);
    ASSERT_TRUE(final_state.state() == v1::PLAN_STATE_EXECUTED ||
                final_state.state() == v1::PLAN_STATE_ABORTED)
        << final_state.reason();
    // A motion the kill cut short counts as started with no pose recorded for it.
    const int done = final_state.poses_done();
    const uint64_t moves = Truth().moves_started() - moves_before;
    if (final_state.state() == v1::PLAN_STATE_EXECUTED) {
      ++executed;
      EXPECT_EQ(done, 3);
      EXPECT_EQ(moves, 3u) << "a pose was moved to twice";
    } else {
      ++aborted;
      EXPECT_NE(final_state.reason().find("interrupted"), std::string::npos)
          << final_state.reason();
      EXPECT_GE(moves, static_cast<uint64_t>(done));
      EXPECT_LE(moves, static_cast<uint64_t>(done) + 1) << "the interrupted plan was resumed";
      // The outcome says what became of the pose being moved to, as the testbed counted it.
      const std::string& why = final_state.reason();
      const bool moved_on = why.find("had reached pose") != std::string::npos ||
                            why.find("still moving to pose") != std::string::npos;
      const bool not_moved = why.find("was not commanded") != std::string::npos;
      EXPECT_TRUE(moved_on || not_moved || why.find("was not reached") != std::string::npos) << why;
      if (moved_on) {
        EXPECT_EQ(moves, static_cast<uint64_t>(done) + 1) << why;
      }
      if (not_moved) {
        EXPECT_EQ(moves, static_cast<uint64_t>(done)) << why;
      }
      ++interrupted_by[why.substr(why.find("; ") + 2, 28)];
    }
    const Downlinked down = Downlink(cursor);
    cursor = down.last_cursor;
    std::vector<int> poses;
    for (const auto& reading : down.readings) {
      EXPECT_EQ(reading.plan_sequence(), static_cast<uint64_t>(i));
      poses.push_back(reading.pose_index());
    }
    ASSERT_EQ(static_cast<int>(poses.size()), done);
    for (int k = 0; k < done; ++k) EXPECT_EQ(poses[static_cast<size_t>(k)], k);
    ASSERT_EQ(down.outcomes.size(), 1u);
    EXPECT_EQ(down.outcomes.begin()->first, static_cast<uint64_t>(i));
    EXPECT_EQ(down.outcomes.begin()->second.size(), 1u);
    ASSERT_NO_FATAL_FAILURE(AdvanceSol());
  }
  for (const auto& [what, n] : interrupted_by) std::cout << "  " << n << " x " << what << "\n";
  std::cout << kills << " kills: " << aborted << " plans interrupted, " << executed
            << " executed in full" << std::endl;
  EXPECT_GT(aborted, 0);  // the kills did land mid-plan
}

TEST_F(RoverDaemonTest, AdvanceSolRefusedOnAutomaticClock) {
  ASSERT_NO_FATAL_FAILURE(StartTestbed());
  json config = Config();
  config["sol"] = {{"manual", false}, {"length_s", 88775}};
  ASSERT_NO_FATAL_FAILURE(StartRoverd(config));
  grpc::ClientContext context;
  v1::AdvanceSolRequest request;
  request.set_sols(1);
  v1::RoverStatus status;
  const grpc::Status result = harness_->rover_stub().AdvanceSol(&context, request, &status);
  EXPECT_EQ(result.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_EQ(GetStatus().sol(), 0);
}

TEST_F(RoverDaemonTest, BadConfigurationNamesTheField) {
  ASSERT_NO_FATAL_FAILURE(StartTestbed());
  json config = Config();
  config["modbus"]["port"] = 70000;
  harness_->WriteConfig(config);
  ChildProcess& roverd = harness_->roverd();
  ASSERT_TRUE(roverd.Start({VGM_ROVERD_BINARY, (dir_ / "rover.json").string()},
                           (dir_ / "roverd.log").string()));
  const auto status = roverd.Wait(10000);
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(WEXITSTATUS(*status), 2);
  EXPECT_NE(roverd.Log().find("modbus.port: 70000 is outside [1, 65535]"), std::string::npos)
      << roverd.Log();
}

// vgm-roverd drives any controller that implements §7, here one written independently in Python
// from the specification alone.
TEST_F(RoverDaemonTest, DrivesAnIndependentControllerImplementation) {
  // No cameras: the move does not capture.
  ASSERT_NO_FATAL_FAILURE(StartIndependentController("127.0.0.1:1"));
  json config = ConfigWithoutVolumes();
  ASSERT_NO_FATAL_FAILURE(StartRoverd(config));
  Eigen::VectorXd target(5);
  target << 0.3, -0.4, 0.5, -0.2, 0.1;
  ASSERT_EQ(Uplink(WithMove(Body(1, 1), target, false)).state(), v1::PLAN_STATE_PENDING);
  const v1::PlanRecord record = WaitFinal(1, 20000);
  EXPECT_EQ(record.state(), v1::PLAN_STATE_EXECUTED) << record.reason();
  const Downlinked down = Downlink();
  ASSERT_EQ(down.readings.size(), 1u);
  for (int j = 0; j < 5; ++j) EXPECT_NEAR(down.readings[0].q_measured().q_rad(j), target[j], 1e-6);
}

// A §7 controller may report a refused target as fault code 1 with its state idle (and move on a
// later command regardless): the daemon reads the fault register, not only the state, before it
// moves and before it calls a fault cleared.
TEST_F(RoverDaemonTest, AFaultCodeWithAnIdleStateIsAFault) {
  ASSERT_NO_FATAL_FAILURE(
      StartIndependentController("127.0.0.1:1", {"--fault-state", "idle", "--limit-rad", "0.5"}));
  ASSERT_NO_FATAL_FAILURE(StartRoverd(ConfigWithoutVolumes()));
  auto moves_started = [this] {
    const std::string log = controller_.Log();
    size_t count = 0;
    for (size_t at = log.find("move started"); at != std::string::npos;
         at = log.find("move started", at + 1)) {
      ++count;
    }
    return count;
  };
  Eigen::VectorXd beyond(5), target(5);
  beyond << 0.6, -0.4, 0.4, -0.2, 0.1;  // joint 1 past this controller's 0.5 rad
  target << 0.3, -0.4, 0.4, -0.2, 0.1;
  ASSERT_EQ(Uplink(WithMove(Body(1, 1), beyond, false)).state(), v1::PLAN_STATE_PENDING);
  const v1::PlanRecord refused = WaitFinal(1, 20000);
  EXPECT_EQ(refused.state(), v1::PLAN_STATE_ABORTED);
  EXPECT_NE(refused.reason().find("controller fault during the move: joint limit"),
            std::string::npos)
      << refused.reason();

  ASSERT_NO_FATAL_FAILURE(AdvanceSol());
  ASSERT_EQ(Uplink(WithMove(Body(2, 2), target, false)).state(), v1::PLAN_STATE_PENDING);
  const v1::PlanRecord held = WaitFinal(2, 20000);
  EXPECT_EQ(held.state(), v1::PLAN_STATE_REJECTED);
  EXPECT_NE(held.reason().find("the controller reports a fault: joint limit (state idle)"),
            std::string::npos)
      << held.reason();
  EXPECT_EQ(moves_started(), 0u) << controller_.Log();

  v1::PlanBody clear = Body(3, 2);
  clear.mutable_clear_fault();
  ASSERT_EQ(Uplink(clear).state(), v1::PLAN_STATE_PENDING);
  const v1::PlanRecord cleared = WaitFinal(3, 20000);
  EXPECT_EQ(cleared.state(), v1::PLAN_STATE_EXECUTED);
  EXPECT_EQ(cleared.reason(), "cleared: joint limit");
  ASSERT_EQ(Uplink(WithMove(Body(4, 2), target, false)).state(), v1::PLAN_STATE_PENDING);
  EXPECT_EQ(WaitFinal(4, 20000).state(), v1::PLAN_STATE_EXECUTED);
  EXPECT_EQ(moves_started(), 1u) << controller_.Log();
}

TEST_F(RoverDaemonTest, DownlinkResumesAfterACutShortPass) {
  ASSERT_NO_FATAL_FAILURE(StartAll());
  std::vector<Eigen::VectorXd> sweep = {Presenting({0.87, -0.10, 0.04}),
                                        Presenting({0.87, -0.16, 0.04})};
  ASSERT_EQ(Uplink(WithSweep(Body(1, 1), sweep)).state(), v1::PLAN_STATE_PENDING);
  ASSERT_EQ(WaitFinal(1, 30000).state(), v1::PLAN_STATE_EXECUTED);
  const Downlinked whole = Downlink();
  ASSERT_EQ(whole.images.size(), 4u);

  // A pass that ends after the first chunk of the first image: the ground keeps the cursor of
  // the last whole record and asks again from there.
  uint64_t last_whole = 0;
  {
    grpc::ClientContext context;
    v1::DownlinkRequest request;
    request.set_chunk_bytes(4096);
    auto reader = harness_->rover_stub().Downlink(&context, request);
    v1::DownlinkRecord record;
    while (reader->Read(&record)) {
      if (record.has_image()) break;
      last_whole = record.cursor();
    }
    context.TryCancel();
    (void)reader->Finish();
  }
  ASSERT_GT(last_whole, 0u);
  const Downlinked rest = Downlink(last_whole);
  EXPECT_EQ(rest.images, whole.images);
  EXPECT_EQ(rest.last_cursor, whole.last_cursor);
  // max_records pages the same records.
  grpc::ClientContext context;
  v1::DownlinkRequest request;
  request.set_max_records(1);
  auto reader = harness_->rover_stub().Downlink(&context, request);
  v1::DownlinkRecord record;
  std::set<uint64_t> cursors;
  while (reader->Read(&record)) cursors.insert(record.cursor());
  EXPECT_TRUE(reader->Finish().ok());
  EXPECT_EQ(cursors.size(), 1u);
}

TEST_F(RoverDaemonTest, TestbedTakesTheTruthOfADataSet) {
  const std::string dataset = (dir_ / "ds").string();
  ASSERT_EQ(std::system((std::string(VGM_BINARY) + " simulate " + VGM_SOURCE_DIR +
                         "/data/testbed --out " + dataset + " --seed 9 > /dev/null 2>&1")
                            .c_str()),
            0);
  auto truth = SimulatedTruth::Read(dataset);
  ASSERT_TRUE(truth.ok()) << truth.status().message();
  ChildProcess& testbed = harness_->testbed();
  ASSERT_TRUE(testbed.Start(
      {VGM_TESTBED_BINARY, std::string(VGM_SOURCE_DIR) + "/data/testbed", "--truth", dataset},
      (dir_ / "testbed.log").string()));
  const auto line = testbed.ReadLine(20000);
  ASSERT_TRUE(line.has_value()) << testbed.Log();
  auto stub = v1::TestbedService::NewStub(
      grpc::CreateChannel(Field(*line, "grpc"), grpc::InsecureChannelCredentials()));
  grpc::ClientContext context;
  v1::TestbedTruth reply;
  ASSERT_TRUE(stub->GetTruth(&context, v1::TruthRequest(), &reply).ok());
  const Execution at_stow =
      truth->Settle(truth->stow(), Eigen::VectorXd::Zero(truth->stow().size()));
  EXPECT_NEAR(reply.tool_x(), at_stow.p_Rover.x(), 1e-12);
  EXPECT_NEAR(reply.tool_y(), at_stow.p_Rover.y(), 1e-12);
  EXPECT_NEAR(reply.tool_z(), at_stow.p_Rover.z(), 1e-12);
}

// camera.kind video_capture end to end: the images downlinked are the frames the source gave.
TEST_F(RoverDaemonTest, VideoCaptureCamerasFromConfiguration) {
  for (const char* side : {"left", "right"}) {
    GrayImage image(64, 48, 8);
    for (size_t i = 0; i < image.pixels.size(); ++i)
      image.pixels[i] = uint16_t((i * (side[0] == 'l' ? 3 : 5)) % 256);
    ASSERT_TRUE(WritePng((dir_ / (std::string(side) + "_000.png")).string(), image).ok());
  }
  ASSERT_NO_FATAL_FAILURE(StartIndependentController(""));
  json config = ConfigWithoutVolumes();
  config["camera"] = {{"kind", "video_capture"},
                      {"left", (dir_ / "left_%03d.png").string()},
                      {"right", (dir_ / "right_%03d.png").string()},
                      {"backend", "images"}};
  ASSERT_NO_FATAL_FAILURE(StartRoverd(config));
  Eigen::VectorXd target(5);
  target << 0.2, -0.3, 0.4, -0.1, 0.1;
  ASSERT_EQ(Uplink(WithMove(Body(1, 1), target, true)).state(), v1::PLAN_STATE_PENDING);
  const v1::PlanRecord record = WaitFinal(1, 60000);
  ASSERT_EQ(record.state(), v1::PLAN_STATE_EXECUTED) << record.reason();
  const Downlinked down = Downlink();
  for (const char* side : {"left", "right"}) {
    auto sent = DecodePng(down.images.at({1, 0, side}), side);
    auto source = ReadPng((dir_ / (std::string(side) + "_000.png")).string());
    ASSERT_TRUE(sent.ok() && source.ok());
    EXPECT_EQ(sent->pixels, source->pixels) << side;
  }
}

}  // namespace
}  // namespace vgm
