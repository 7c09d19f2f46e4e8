// The daemon's core in process: a real rover database behind a store that can be made to
// refuse, the in-process controller twin over the simulated joints, a manual sol clock.
#include "vgm/rover/rover.h"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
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

 private:
  std::unique_ptr<RoverStore> store_;
};

class NoCamera final : public StereoCamera {
 public:
  StatusOr<StereoFrame> Capture() override { return Internal("no camera in this test"); }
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
    auto opened = RoverStore::Open(dir + "/rover.db");
    ASSERT_TRUE(opened.ok()) << opened.status().message();
    auto store = std::make_unique<RefusingStore>(std::move(*opened));
    store_ = store.get();
    sim_ = std::make_shared<JointSimulator>(
        SimulatedTruth::Draw(nominal_, *ErrorSources::Parse("none"), 1), JointMotionOptions{});
    keys_ = GenerateKeyPair();
    RoverConfig config;
    config.motion.settle_ms = 10;
    config.motion.idle_poll_ms = 20;
    auto sim = sim_;
    rover_ = std::make_unique<Rover>(
        config, DhChain(nominal_.arm), std::move(store),
        [sim]() -> StatusOr<std::unique_ptr<ArmController>> {
          return MakeSimulatedArmController(sim);
        },
        std::make_unique<NoCamera>(), keys_.public_key, SolClock::Manual(1, 1000));
    ASSERT_TRUE(rover_->Start().ok());
  }
  void TearDown() override {
    if (rover_) rover_->Shutdown();
  }

  v1::SignedPlan Move(uint64_t sequence, int64_t sol, double dq) const {
    v1::PlanBody body;
    body.set_sequence(sequence);
    body.set_sol(sol);
    body.set_expires_unix_ms(UnixMs() + 3600 * 1000);
    body.set_plan_id("test-" + std::to_string(sequence));
    Eigen::VectorXd q = sim_->truth().stow();
    q[0] += dq;
    for (int i = 0; i < q.size(); ++i) body.mutable_move()->mutable_target()->add_q_rad(q[i]);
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

}  // namespace
}  // namespace vgm
