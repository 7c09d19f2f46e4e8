// The rover daemon's core: verifies and queues uplinked plans, executes at most one per sol
// through fault protection, the arm controller and the cameras, and keeps every outcome and
// product in the rover database for downlink.
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include "vgm/common/clock.h"
#include "vgm/hw/arm_controller.h"
#include "vgm/hw/stereo_camera.h"
#include "vgm/plan/plan_signing.h"
#include "vgm/rover/config.h"
#include "vgm/rover/fault_protection.h"
#include "vgm/rover/sol_clock.h"
#include "vgm/storage/rover_store.h"
#include "vgm/v1/rover.pb.h"

namespace vgm {

using ControllerFactory = std::function<StatusOr<std::unique_ptr<ArmController>>()>;

class Rover {
 public:
  Rover(const RoverConfig& config, DhChain chain, std::unique_ptr<RoverStore> store,
        ControllerFactory connect, std::unique_ptr<StereoCamera> camera, PublicKey ground_key,
        SolClock clock);
  ~Rover();

  // Settles what a previous run left executing (aborted, never resumed), then starts the
  // executor thread.
  Status Start();
  void Shutdown();

  v1::UplinkReply Uplink(const v1::SignedPlan& plan);
  v1::RoverStatus GetStatus();
  // kInvalidInput when sols < 1; kNoSolution when the clock is not manual.
  StatusOr<v1::RoverStatus> AdvanceSol(int64_t sols);
  StatusOr<std::vector<OutboxRecord>> OutboxAfter(uint64_t cursor, uint32_t limit);
  uint32_t chunk_bytes() const { return config_.downlink_chunk_bytes; }

 private:
  struct Snapshot {
    Eigen::VectorXd q_measured;
    std::string controller_state = "unknown";
    std::string fault;
  };

  // Refused uplinks the rover cannot attribute to a plan, per refusal code and window.
  struct RefusalTally {
    int64_t window_start_ms = 0;
    int recorded = 0;        // one by one in this window
    int64_t suppressed = 0;  // counted, not yet summarised
    int64_t last_unix_ms = 0;
    std::string last_reason;
  };
  static constexpr int kRefusalsRecordedPerWindow = 5;
  static constexpr int64_t kRefusalWindowMs = 60'000;
  static std::string SuppressedKey(v1::UplinkRefusal refusal);  // its count in rover.db
  // Appends the summary of what `tally` counted (under uplink_mutex_).
  void FlushRefusals(v1::UplinkRefusal refusal, RefusalTally* tally);
  void FlushAllRefusals(bool window_ended_only);

  int64_t CurrentSol();
  void Wake();  // the executor, now
  v1::UplinkReply Reject(const StoredPlan* plan, uint64_t sequence, v1::UplinkRefusal refusal,
                         const std::string& reason);
  Status CheckStatic(const v1::PlanBody& body, std::vector<Eigen::VectorXd>* poses) const;
  // Why a plan signed for another rover_id is not this rover's; empty when it is.
  std::string WrongRover(const v1::PlanBody& body) const;

  void ExecutorLoop();
  void Step();
  void Execute(StoredPlan plan);
  // Moves to q and waits for arrival; the reading afterwards. `past_the_pose`: q is the point
  // past a pose that its approach goes through first, which the store keeps with the command
  // for a restart's diagnosis.
  StatusOr<ControllerStatus> MoveTo(const Eigen::VectorXd& q, bool past_the_pose = false);
  // Records the side a move from q_from (measured) to q_target (commanded) drove each joint.
  void NoteApproach(const Eigen::VectorXd& q_from, const Eigen::VectorXd& q_target);
  // Records the plan's outcome with its products. When the database refuses, the outcome is not
  // lost silently: the daemon latches a storage fault (reported in GetStatus) and runs no other
  // plan, since it can no longer keep each plan's one outcome.
  void Finish(StoredPlan* plan, PlanState state, const std::string& reason,
              std::vector<OutboxRecord> records = {});
  // A state change before the outcome (executing, a pose done); false, with the storage fault
  // latched, when the database refuses it.
  bool Record(const StoredPlan& plan, const std::vector<OutboxRecord>& records);
  void LatchStorageFault(const std::string& what, const Status& refused);
  std::string StorageFault();  // the latched fault, empty if none
  // Reads the controller for the status snapshot; a failure is what the snapshot then says.
  void PollController();
  // The next command's sequence, its counter stored before it is used (and returned in
  // `counter`, if given).
  StatusOr<uint16_t> NextCommandSequence(int64_t* counter = nullptr);
  // After a restart: what became of the last command sent before it (the controller's word),
  // for the outcome of the plan it interrupted; halts a move still under way.
  std::string HaltAndDescribeLastCommand(const StoredPlan& plan);
  StatusOr<ControllerStatus> ReadController();
  void StopArm();
  void ClearControllerFault(StoredPlan* plan, const ControllerStatus& status);

  const RoverConfig config_;
  const DhChain chain_;
  const FaultProtection protection_;
  std::unique_ptr<RoverStore> store_;
  ControllerFactory connect_;
  std::unique_ptr<ArmController> controller_;  // the executor thread's own
  bool stop_owed_ = false;                     // executor thread: a stop not yet delivered
  // Executor thread: per joint, the way the last move drove it (+1, -1; 0 not moved since the
  // daemon started). A joint a move leaves where it was keeps its side.
  Eigen::VectorXd approach_;
  std::unique_ptr<StereoCamera> camera_;
  const PublicKey ground_key_;

  std::mutex clock_mutex_;
  SolClock clock_;

  std::mutex uplink_mutex_;  // one uplink verified and recorded at a time
  std::map<v1::UplinkRefusal, RefusalTally> refusals_;  // under uplink_mutex_

  std::mutex snapshot_mutex_;
  Snapshot snapshot_;
  std::string storage_fault_;  // under snapshot_mutex_; latched until restart

  std::mutex wake_mutex_;
  std::condition_variable wake_;
  bool woken_ = false;
  std::atomic<bool> stop_{false};
  std::thread executor_;
};

}  // namespace vgm

namespace vgm {
// The configured clock; a manual sol and an implicit epoch persist in the rover database.
StatusOr<SolClock> MakeSolClock(const SolConfig& config, RoverStore& store);
}  // namespace vgm
