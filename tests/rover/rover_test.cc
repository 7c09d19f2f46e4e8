// The daemon's core in process: a real rover database behind a store that can be made to
// refuse, the in-process controller twin over the simulated joints, a manual sol clock.
#include "vgm/rover/rover.h"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <limits>
#include <thread>

#include "vgm/io/dataset.h"
#include "vgm/testbed/joint_simulator.h"

namespace vgm {
namespace {

// The real store, refusing every plan update once `refuse` is set (a full disk, say).
class RefusingStore final : public RoverStore {
 public:
  explicit RefusingStore(std::unique_ptr<RoverStore> store) : store_(std::move(store)) {}
  std::atomic<bool> refuse{false};

  Status InsertPlan(const StoredPlan& p, const std::vector<OutboxRecord>& r) override {
    return store_->InsertPlan(p, r);
  }
  Status UpdatePlan(const StoredPlan& p, const std::vector<OutboxRecord>& r) override {
    if (refuse) return Internal("disk I/O error");
    return store_->UpdatePlan(p, r);
  }
  Status Append(const std::vector<OutboxRecord>& r) override { return store_->Append(r); }
  StatusOr<std::optional<StoredPlan>> FindPlan(uint64_t s) override { return store_->FindPlan(s); }
  StatusOr<std::vector<StoredPlan>> Plans(std::optional<PlanState> s) override {
    return store_->Plans(s);
  }
  StatusOr<uint64_t> HighestSequence() override { return store_->HighestSequence(); }
  StatusOr<std::vector<OutboxRecord>> OutboxAfter(uint64_t c, uint32_t l) override {
    return store_->OutboxAfter(c, l);
  }
  StatusOr<uint64_t> LastCursor() override { return store_->LastCursor(); }
  StatusOr<std::optional<int64_t>> GetValue(const std::string& k) override {
    return store_->GetValue(k);
  }
  Status SetValue(const std::string& k, int64_t v) override { return store_->SetValue(k, v); }
  Status ProbeWritable() override {
    if (refuse) return Internal("disk I/O error");
    return store_->ProbeWritable();
  }

 private:
  std::unique_ptr<RoverStore> store_;
};

class NoCamera final : public StereoCamera {
 public:
  StatusOr<StereoFrame> Capture() override { return Internal("no camera in this test"); }
};

// Images of a given size (the rover does not decode them); `on_capture` sees each capture's
// number, from 1.
class FakeCamera final : public StereoCamera {
 public:
  FakeCamera(size_t png_bytes, std::function<void(int)> on_capture)
      : png_bytes_(png_bytes), on_capture_(std::move(on_capture)) {}
  StatusOr<StereoFrame> Capture() override {
    on_capture_(++captures_);
    return StereoFrame{std::string(png_bytes_, 'x'), std::string(png_bytes_, 'y'), UnixMs()};
  }

 private:
  size_t png_bytes_;
  std::function<void(int)> on_capture_;
  int captures_ = 0;
};

class RoverTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string dir = ::testing::TempDir() + "/rover_test_" +
                            ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    auto nominal = ReadNominalSystem(VGM_SOURCE_DIR "/data/testbed");
    ASSERT_TRUE(nominal.ok()) << nominal.status().message();
    nominal_ = *nominal;
    dir_ = dir;
    sim_ = std::make_shared<JointSimulator>(
        SimulatedTruth::Draw(nominal_, *ErrorSources::Parse("none"), 1), JointMotionOptions{});
    keys_ = GenerateKeyPair();
    config_.motion.settle_ms = 10;
    config_.motion.idle_poll_ms = 20;
    StartRover(std::make_unique<NoCamera>());
  }
  // A rover on a fresh database in sol 1 with config_ and `camera` (the previous one shut down).
  void StartRover(std::unique_ptr<StereoCamera> camera, bool same_database = false) {
    if (rover_) rover_->Shutdown();
    rover_.reset();
    if (!same_database) ++databases_;
    auto opened = RoverStore::Open(dir_ + "/rover" + std::to_string(databases_) + ".db");
    ASSERT_TRUE(opened.ok()) << opened.status().message();
    auto store = std::make_unique<RefusingStore>(std::move(*opened));
    store_ = store.get();
    auto sim = sim_;
    rover_ = std::make_unique<Rover>(
        config_, DhChain(nominal_.arm), std::move(store),
        [sim]() -> StatusOr<std::unique_ptr<ArmController>> {
          return MakeSimulatedArmController(sim);
        },
        std::move(camera), keys_.public_key, SolClock::Manual(1, 1000));
    ASSERT_TRUE(rover_->Start().ok());
  }
  void TearDown() override {
    if (rover_) rover_->Shutdown();
  }

  // A plan's body without its command, for this rover.
  v1::PlanBody Body(uint64_t sequence, int64_t sol, const std::string& id) const {
    v1::PlanBody body;
    body.set_sequence(sequence);
    body.set_sol(sol);
    body.set_expires_unix_ms(UnixMs() + 3600 * 1000);
    body.set_plan_id(id + "-" + std::to_string(sequence));
    body.set_rover_id(config_.rover_id);
    return body;
  }
  v1::SignedPlan Move(uint64_t sequence, int64_t sol, double dq) const {
    v1::PlanBody body = Body(sequence, sol, "test");
    Eigen::VectorXd q = sim_->truth().stow();
    q[0] += dq;
    for (int i = 0; i < q.size(); ++i) body.mutable_move()->mutable_target()->add_q_rad(q[i]);
    return SignPlan(body, keys_.secret_key);
  }
  // A sweep of `poses` small steps of the first joint from stow.
  v1::SignedPlan Sweep(uint64_t sequence, int64_t sol, int poses) const {
    v1::PlanBody body = Body(sequence, sol, "sweep");
    for (int k = 0; k < poses; ++k) {
      Eigen::VectorXd q = sim_->truth().stow();
      q[0] += 0.02 * (k % 10);
      v1::JointVector* pose = body.mutable_sweep()->add_poses();
      for (int i = 0; i < q.size(); ++i) pose->add_q_rad(q[i]);
    }
    return SignPlan(body, keys_.secret_key);
  }
  // The plan's state once it is no longer pending, or pending after timeout_ms.
  v1::PlanRecord WaitFor(uint64_t sequence, int timeout_ms) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    v1::PlanRecord last;
    while (std::chrono::steady_clock::now() < deadline) {
      const v1::RoverStatus status = rover_->GetStatus();
      for (const v1::PlanRecord& p : status.plans()) {
        if (p.sequence() == sequence) last = p;
      }
      if (last.state() != v1::PLAN_STATE_PENDING && last.state() != v1::PLAN_STATE_EXECUTING &&
          last.sequence() != 0) {
        return last;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return last;
  }

  NominalSystem nominal_;
  std::string dir_;
  int databases_ = 0;
  RoverConfig config_;
  RefusingStore* store_ = nullptr;
  std::shared_ptr<JointSimulator> sim_;
  KeyPair keys_;
  std::unique_ptr<Rover> rover_;
};

TEST_F(RoverTest, ExecutesAnApprovedMoveInItsSol) {
  ASSERT_EQ(rover_->Uplink(Move(1, 1, 0.05)).plan().state(), v1::PLAN_STATE_PENDING);
  EXPECT_EQ(WaitFor(1, 10000).state(), v1::PLAN_STATE_EXECUTED);
  EXPECT_EQ(sim_->moves_started(), 1u);
  EXPECT_TRUE(rover_->GetStatus().fault().empty()) << rover_->GetStatus().fault();
}

// An outcome the database will not record is a latched fault, reported, and no later plan
// moves the arm: the daemon can no longer keep each plan's one outcome.
TEST_F(RoverTest, AnOutcomeTheDatabaseRefusesLatchesAStorageFault) {
  ASSERT_EQ(rover_->Uplink(Move(1, 1, 0.05)).plan().state(), v1::PLAN_STATE_PENDING);
  ASSERT_EQ(WaitFor(1, 10000).state(), v1::PLAN_STATE_EXECUTED);
  ASSERT_EQ(rover_->Uplink(Move(2, 2, 0.10)).plan().state(), v1::PLAN_STATE_PENDING);
  store_->refuse = true;
  ASSERT_TRUE(rover_->AdvanceSol(1).ok());
  // The move runs (marking it executing is refused first: it never starts).
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const std::string fault = rover_->GetStatus().fault();
  EXPECT_NE(fault.find("rover database refused plan 2 executing: disk I/O error"),
            std::string::npos)
      << fault;
  EXPECT_NE(fault.find("no plan runs until the daemon restarts"), std::string::npos) << fault;
  EXPECT_EQ(sim_->moves_started(), 1u);
  // Even with the database back, the latch holds: a plan for the next sol does not run.
  store_->refuse = false;
  ASSERT_EQ(rover_->Uplink(Move(3, 3, 0.15)).plan().state(), v1::PLAN_STATE_PENDING);
  ASSERT_TRUE(rover_->AdvanceSol(1).ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_EQ(sim_->moves_started(), 1u);
  EXPECT_EQ(WaitFor(3, 100).state(), v1::PLAN_STATE_PENDING);
}

TEST_F(RoverTest, OrdersSequencesAsUnsignedSixtyFourBitNumbers) {
  constexpr uint64_t kTop = std::numeric_limits<uint64_t>::max();
  ASSERT_EQ(rover_->Uplink(Move(kTop, 1, 0.05)).refusal(), v1::UPLINK_REFUSAL_NONE);
  EXPECT_EQ(rover_->Uplink(Move((uint64_t{1} << 63) + 7, 1, 0.05)).refusal(),
            v1::UPLINK_REFUSAL_OUT_OF_ORDER);
  EXPECT_EQ(rover_->Uplink(Move(3, 1, 0.05)).refusal(), v1::UPLINK_REFUSAL_OUT_OF_ORDER);
  EXPECT_EQ(rover_->GetStatus().highest_sequence(), kTop);
  EXPECT_EQ(WaitFor(kTop, 10000).state(), v1::PLAN_STATE_EXECUTED);
  EXPECT_EQ(sim_->moves_started(), 1u);
}

TEST_F(RoverTest, AdvanceSolStopsAtTheLastSolItCounts) {
  const auto refused = rover_->AdvanceSol(std::numeric_limits<int64_t>::max() - 10);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("would pass sol 1000000000"), std::string::npos)
      << refused.status().message();
  EXPECT_EQ(rover_->GetStatus().sol(), 1);
  ASSERT_TRUE(rover_->AdvanceSol(kMaxSol - 1).ok());
  EXPECT_EQ(rover_->GetStatus().sol(), kMaxSol);
  EXPECT_FALSE(rover_->AdvanceSol(1).ok());
  EXPECT_EQ(rover_->GetStatus().sol(), kMaxSol);
}

TEST_F(RoverTest, RefusesAPlanTooFarAheadOrTooLong) {
  const v1::UplinkReply ahead = rover_->Uplink(Move(1, 1 + config_.plans.max_sols_ahead + 1, 0.05));
  EXPECT_EQ(ahead.refusal(), v1::UPLINK_REFUSAL_WRONG_SOL);
  EXPECT_NE(ahead.plan().reason().find("plans.max_sols_ahead"), std::string::npos)
      << ahead.plan().reason();
  EXPECT_EQ(rover_->Uplink(Move(2, 1 + config_.plans.max_sols_ahead, 0.05)).refusal(),
            v1::UPLINK_REFUSAL_NONE);
  const v1::UplinkReply longer = rover_->Uplink(Sweep(3, 1, config_.plans.max_poses + 1));
  EXPECT_EQ(longer.refusal(), v1::UPLINK_REFUSAL_FAULT_PROTECTION);
  EXPECT_NE(longer.plan().reason().find("more than plans.max_poses (500)"), std::string::npos)
      << longer.plan().reason();
  EXPECT_EQ(sim_->moves_started(), 0u);
}

TEST_F(RoverTest, AbortsASweepBeforeItsImagesPassTheBound) {
  config_.plans.max_image_bytes = 5000;  // two poses of 2 x 1000 bytes fit, not three
  StartRover(std::make_unique<FakeCamera>(1000, [](int) {}));
  ASSERT_EQ(rover_->Uplink(Sweep(1, 1, 5)).refusal(), v1::UPLINK_REFUSAL_NONE);
  const v1::PlanRecord done = WaitFor(1, 20000);
  EXPECT_EQ(done.state(), v1::PLAN_STATE_ABORTED);
  EXPECT_EQ(done.poses_done(), 2);
  EXPECT_NE(done.reason().find("pose 2 of 5: its images would pass plans.max_image_bytes"),
            std::string::npos)
      << done.reason();
  EXPECT_EQ(sim_->moves_started(), 3u);  // the third pose was reached, not imaged
}

TEST_F(RoverTest, ASweepNeverRunsPastItsSol) {
  Rover* rover = nullptr;
  StartRover(std::make_unique<FakeCamera>(100, [&rover](int capture) {
    if (capture == 2) {
      EXPECT_TRUE(rover->AdvanceSol(1).ok());  // the sol ends during pose 1
    }
  }));
  rover = rover_.get();
  ASSERT_EQ(rover_->Uplink(Sweep(1, 1, 5)).refusal(), v1::UPLINK_REFUSAL_NONE);
  const v1::PlanRecord done = WaitFor(1, 20000);
  EXPECT_EQ(done.state(), v1::PLAN_STATE_ABORTED);
  EXPECT_EQ(done.poses_done(), 2);
  EXPECT_NE(done.reason().find("sol 1 ended (now sol 2) before pose 2 of 5"), std::string::npos)
      << done.reason();
  EXPECT_EQ(sim_->moves_started(), 2u);
}

TEST_F(RoverTest, CoalescesRefusedUplinksInItsOutbox) {
  v1::SignedPlan unsigned_plan = Move(1, 1, 0.05);
  unsigned_plan.clear_signature();
  for (int i = 0; i < 50; ++i) {
    ASSERT_EQ(rover_->Uplink(unsigned_plan).refusal(), v1::UPLINK_REFUSAL_UNVERIFIED);
  }
  // Five one by one; the other 45 counted in rover.db, not in the outbox.
  EXPECT_EQ(rover_->OutboxAfter(0, 0).value().size(), 5u);
  EXPECT_EQ(store_->GetValue("refusals_not_recorded_1").value(), 45);
  // Shut down, the count becomes one summary record.
  rover_->Shutdown();
  const auto records = store_->OutboxAfter(0, 0).value();
  ASSERT_EQ(records.size(), 6u);
  v1::PlanRecord summary;
  ASSERT_TRUE(summary.ParseFromString(records.back().payload));
  EXPECT_EQ(summary.state(), v1::PLAN_STATE_REJECTED);
  EXPECT_EQ(summary.sequence(), 0u);
  EXPECT_NE(summary.reason().find("45 more refused uplinks (UPLINK_REFUSAL_UNVERIFIED)"),
            std::string::npos)
      << summary.reason();
  EXPECT_EQ(store_->GetValue("refusals_not_recorded_1").value(), 0);
  EXPECT_EQ(sim_->moves_started(), 0u);
}

TEST_F(RoverTest, SummarisesRefusalsCountedBeforeARestart) {
  // A count left in rover.db (a kill -9 before its summary) is summarised at the next start.
  ASSERT_TRUE(store_->SetValue("refusals_not_recorded_2", 7).ok());
  StartRover(std::make_unique<NoCamera>(), /*same_database=*/true);
  const auto records = rover_->OutboxAfter(0, 0).value();
  ASSERT_EQ(records.size(), 1u);
  v1::PlanRecord summary;
  ASSERT_TRUE(summary.ParseFromString(records[0].payload));
  EXPECT_NE(summary.reason().find("7 more refused uplinks (UPLINK_REFUSAL_REPLAY)"),
            std::string::npos)
      << summary.reason();
}

TEST_F(RoverTest, RunsOnlyPlansSignedForItsOwnIdentity) {
  v1::PlanBody body;
  ASSERT_TRUE(body.ParseFromString(Move(1, 1, 0.05).body()));
  body.set_rover_id("another-rover");
  const v1::UplinkReply refused = rover_->Uplink(SignPlan(body, keys_.secret_key));
  EXPECT_EQ(refused.refusal(), v1::UPLINK_REFUSAL_WRONG_ROVER);
  EXPECT_NE(refused.plan().reason().find("the plan is for 'another-rover', this rover is "
                                         "'vgm-rover'"),
            std::string::npos)
      << refused.plan().reason();
  // Its sequence stays free for this rover's own plan 1.
  ASSERT_EQ(rover_->Uplink(Move(1, 1, 0.05)).refusal(), v1::UPLINK_REFUSAL_NONE);
  EXPECT_EQ(WaitFor(1, 10000).state(), v1::PLAN_STATE_EXECUTED);
  EXPECT_EQ(sim_->moves_started(), 1u);
}

}  // namespace
}  // namespace vgm
