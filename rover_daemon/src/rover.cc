#include "vgm/rover/rover.h"

#include <chrono>
#include <cmath>
#include <iostream>

#include "vgm/io/text.h"
#include "vgm/rpc/plan_state_wire.h"

namespace vgm {

namespace {

v1::PlanRecord ToRecord(const StoredPlan& plan) {
  v1::PlanRecord record;
  record.set_sequence(plan.sequence);
  record.set_sol(plan.sol);
  record.set_plan_id(plan.plan_id);
  record.set_state(rpc::ToWire(plan.state));
  record.set_reason(plan.reason);
  record.set_poses_done(plan.poses_done);
  record.set_poses_total(plan.poses_total);
  record.set_received_unix_ms(plan.received_unix_ms);
  record.set_started_unix_ms(plan.started_unix_ms);
  record.set_finished_unix_ms(plan.finished_unix_ms);
  return record;
}

OutboxRecord OutcomeRecord(const v1::PlanRecord& record) {
  return {.kind = "outcome",
          .plan_sequence = record.sequence(),
          .pose_index = -1,
          .camera = "",
          .payload = record.SerializeAsString()};
}

void ToProto(const Eigen::VectorXd& q, v1::JointVector* out) {
  for (int i = 0; i < q.size(); ++i) out->add_q_rad(q[i]);
}

std::vector<Eigen::VectorXd> Poses(const v1::PlanBody& body) {
  std::vector<Eigen::VectorXd> poses;
  auto add = [&](const v1::JointVector& v) {
    poses.push_back(Eigen::Map<const Eigen::VectorXd>(v.q_rad().data(), v.q_rad_size()));
  };
  if (body.has_move()) add(body.move().target());
  if (body.has_sweep()) {
    for (const auto& pose : body.sweep().poses()) add(pose);
  }
  return poses;
}

bool Captures(const v1::PlanBody& body) { return body.has_sweep() || body.move().capture(); }

// The way a joint moves from `from` to `to`: +1 up, -1 down, 0 when its target in whole
// microradians, the units the controller is commanded in (the Modbus map), is its start.
double SideOfMove(double from, double to) {
  const double delta_urad = std::round(1e6 * to) - std::round(1e6 * from);
  return delta_urad > 0 ? 1.0 : delta_urad < 0 ? -1.0 : 0.0;
}

// The side each joint is to end the move from (empty: none asked for).
Eigen::VectorXd RequestedApproach(const v1::PlanBody& body) {
  Eigen::VectorXd side(body.has_move() ? body.move().approach_size() : 0);
  for (int j = 0; j < side.size(); ++j) side[j] = body.move().approach(j);
  return side;
}

Status CheckRequestedApproach(const Eigen::VectorXd& side, const Eigen::VectorXd& target) {
  if (side.size() == 0) return Status::Ok();
  if (side.size() != target.size()) {
    return InvalidInput("the move asks for " + std::to_string(side.size()) +
                        " approach sides for " + std::to_string(target.size()) + " joints");
  }
  for (int j = 0; j < side.size(); ++j) {
    if (side[j] != -1 && side[j] != 0 && side[j] != 1) {
      return InvalidInput("the move's approach " + std::to_string(j + 1) + " is " +
                          FormatDouble(side[j]) + ", not -1, 0 or 1");
    }
  }
  return Status::Ok();
}

// The poses a move goes through to end at `target` with each joint driven from the side asked
// for: first past the target by `overshoot` on every joint that would arrive from the other side
// (or that stays still, last driven from the other side or from an unknown one), then the
// target.
std::vector<Eigen::VectorXd> ApproachLegs(const Eigen::VectorXd& q_from,
                                          const Eigen::VectorXd& target,
                                          const Eigen::VectorXd& side,
                                          const Eigen::VectorXd& known_approach, double overshoot) {
  if (side.size() != target.size() || q_from.size() != target.size()) return {target};
  Eigen::VectorXd past = target;
  bool needed = false;
  for (int j = 0; j < target.size(); ++j) {
    if (side[j] == 0) continue;
    double natural = SideOfMove(q_from[j], target[j]);
    if (natural == 0 && known_approach.size() == target.size()) natural = known_approach[j];
    if (natural == side[j]) continue;
    past[j] = target[j] - side[j] * overshoot;
    needed = true;
  }
  if (!needed) return {target};
  return {past, target};
}

}  // namespace

Rover::Rover(const RoverConfig& config, DhChain chain, std::unique_ptr<RoverStore> store,
             ControllerFactory connect, std::unique_ptr<StereoCamera> camera, PublicKey ground_key,
             SolClock clock)
    : config_(config),
      chain_(chain),
      protection_(std::move(chain), config.fault_protection),
      store_(std::move(store)),
      connect_(std::move(connect)),
      camera_(std::move(camera)),
      ground_key_(ground_key),
      clock_(std::move(clock)) {}

Rover::~Rover() { Shutdown(); }

Status Rover::Start() {
  VGM_ASSIGN_OR_RETURN(std::vector<StoredPlan> interrupted, store_->Plans(PlanState::kExecuting));
  for (StoredPlan& plan : interrupted) {
    // Never resumed: the arm's state after a restart is not what the plan was checked against,
    // and a plan runs at most once. The ground re-plans from the downlinked outcome, which says
    // whether the pose being moved to was reached.
    const std::string last = HaltAndDescribeLastCommand(plan);
    Finish(&plan, PlanState::kAborted,
           "interrupted: the daemon restarted after pose " + std::to_string(plan.poses_done) +
               " of " + std::to_string(plan.poses_total) + "; " + last + "; not resumed");
    if (const std::string fault = StorageFault(); !fault.empty()) return Internal(fault);
  }
  // Refusals counted but not summarised before a restart.
  for (int code = v1::UplinkRefusal_MIN; code <= v1::UplinkRefusal_MAX; ++code) {
    if (!v1::UplinkRefusal_IsValid(code)) continue;
    const auto refusal = static_cast<v1::UplinkRefusal>(code);
    VGM_ASSIGN_OR_RETURN(std::optional<int64_t> count, store_->GetValue(SuppressedKey(refusal)));
    if (count.value_or(0) > 0) {
      RefusalTally& tally = refusals_[refusal];
      tally.suppressed = *count;
      tally.last_reason = "(before the daemon restarted)";
      tally.window_start_ms = tally.last_unix_ms = UnixMs();
      FlushRefusals(refusal, &tally);
    }
  }
  executor_ = std::thread([this] { ExecutorLoop(); });
  return Status::Ok();
}

void Rover::Shutdown() {
  stop_ = true;
  Wake();
  if (executor_.joinable()) executor_.join();
  FlushAllRefusals(false);
}

void Rover::Wake() {
  {
    std::lock_guard lock(wake_mutex_);
    woken_ = true;
  }
  wake_.notify_all();
}

int64_t Rover::CurrentSol() {
  std::lock_guard lock(clock_mutex_);
  return clock_.CurrentSol();
}

v1::UplinkReply Rover::Reject(const StoredPlan* plan, uint64_t sequence, v1::UplinkRefusal refusal,
                              const std::string& reason) {
  v1::UplinkReply reply;
  reply.set_refusal(refusal);
  v1::PlanRecord& record = *reply.mutable_plan();
  if (plan != nullptr) {
    std::cerr << "vgm-roverd: plan " << sequence << " rejected: " << reason << std::endl;
    StoredPlan rejected = *plan;
    rejected.state = PlanState::kRejected;
    rejected.reason = reason;
    rejected.finished_unix_ms = UnixMs();
    record = ToRecord(rejected);
    const Status stored = store_->InsertPlan(rejected, {OutcomeRecord(record)});
    if (!stored.ok()) record.set_reason(reason + " (and not recorded: " + stored.message() + ")");
    return reply;
  }
  // Not a plan the rover can attribute (unverified, or a sequence already taken): the queue is
  // untouched; the outbox keeps the refusal under sequence 0, so every plan's own outcome stays
  // the only record with its sequence. The reply names the sequence. Anyone who reaches the
  // port can send these, so they are coalesced: the first few of each kind per window one by
  // one, the rest counted (the count survives a restart) and recorded as one summary.
  record.set_state(v1::PLAN_STATE_REJECTED);
  record.set_reason(reason);
  record.set_received_unix_ms(UnixMs());
  record.set_finished_unix_ms(record.received_unix_ms());
  RefusalTally& tally = refusals_[refusal];
  if (record.received_unix_ms() - tally.window_start_ms >= kRefusalWindowMs) {
    FlushRefusals(refusal, &tally);
    tally = RefusalTally();
    tally.window_start_ms = record.received_unix_ms();
  }
  Status stored = Status::Ok();
  if (tally.recorded < kRefusalsRecordedPerWindow) {
    ++tally.recorded;
    std::cerr << "vgm-roverd: plan " << sequence << " rejected: " << reason << std::endl;
    stored = store_->Append({OutcomeRecord(record)});
  } else {
    ++tally.suppressed;
    tally.last_reason = reason;
    tally.last_unix_ms = record.received_unix_ms();
    stored = store_->SetValue(SuppressedKey(refusal), tally.suppressed);
  }
  record.set_sequence(sequence);
  if (!stored.ok()) record.set_reason(reason + " (and not recorded: " + stored.message() + ")");
  return reply;
}

std::string Rover::SuppressedKey(v1::UplinkRefusal refusal) {
  return "refusals_not_recorded_" + std::to_string(static_cast<int>(refusal));
}

void Rover::FlushRefusals(v1::UplinkRefusal refusal, RefusalTally* tally) {
  if (tally->suppressed == 0) return;
  v1::PlanRecord summary;
  summary.set_state(v1::PLAN_STATE_REJECTED);
  summary.set_reason(std::to_string(tally->suppressed) + " more refused uplinks (" +
                     v1::UplinkRefusal_Name(refusal) + ") up to " +
                     std::to_string(tally->last_unix_ms) +
                     " ms (Unix), the last: " + tally->last_reason);
  summary.set_received_unix_ms(tally->window_start_ms);
  summary.set_finished_unix_ms(tally->last_unix_ms);
  std::cerr << "vgm-roverd: " << summary.reason() << std::endl;
  // The summary and the cleared count commit apart: a crash between them repeats a count, it
  // never loses one.
  if (!store_->Append({OutcomeRecord(summary)}).ok()) return;  // counted still: tried again
  tally->suppressed = 0;
  if (const Status cleared = store_->SetValue(SuppressedKey(refusal), 0); !cleared.ok()) {
    std::cerr << "vgm-roverd: the count stays in rover.db, to be summarised again: "
              << cleared.message() << std::endl;
  }
}

void Rover::FlushAllRefusals(bool window_ended_only) {
  std::lock_guard lock(uplink_mutex_);
  const int64_t now = UnixMs();
  for (auto& [refusal, tally] : refusals_) {
    if (!window_ended_only || now - tally.window_start_ms >= kRefusalWindowMs) {
      FlushRefusals(refusal, &tally);
    }
  }
}

std::string Rover::WrongRover(const v1::PlanBody& body) const {
  if (body.rover_id() == config_.rover_id) return "";
  return "wrong rover: the plan is for '" + body.rover_id() + "', this rover is '" +
         config_.rover_id + "'";
}

Status Rover::CheckStatic(const v1::PlanBody& body, std::vector<Eigen::VectorXd>* poses) const {
  if (body.has_clear_fault()) return Status::Ok();
  if (!body.has_move() && !body.has_sweep()) return InvalidInput("the plan has no command");
  if (body.has_move() && !body.move().has_target()) return InvalidInput("the move has no target");
  *poses = Poses(body);
  const Eigen::VectorXd side = RequestedApproach(body);
  if (body.has_move() && side.size() > 0) {
    VGM_RETURN_IF_ERROR(CheckRequestedApproach(side, poses->front()));
    // Whether the arm must go past its target is known only at execution: every joint that asks
    // for a side is checked past it here.
    const Eigen::VectorXd past = poses->front() - config_.motion.approach_overshoot_rad * side;
    VGM_RETURN_IF_ERROR(
        protection_.CheckPath(poses->front(), {past, poses->front()})
            .WithContext("going past the target to end from the sides asked for (by " +
                         FormatDouble(config_.motion.approach_overshoot_rad) +
                         " rad, motion.approach_overshoot_rad; pose 0 is past the target, pose 1 "
                         "the target)"));
  }
  if (poses->empty()) return InvalidInput("the sweep has no poses");
  if (poses->size() > static_cast<size_t>(config_.plans.max_poses)) {
    return InvalidInput("the sweep has " + std::to_string(poses->size()) +
                        " poses, more than plans.max_poses (" +
                        std::to_string(config_.plans.max_poses) + ")");
  }
  // Where the arm starts is known only at execution, when the whole path is checked again.
  return protection_.CheckPath(poses->front(), *poses);
}

v1::UplinkReply Rover::Uplink(const v1::SignedPlan& signed_plan) {
  std::lock_guard lock(uplink_mutex_);
  StatusOr<v1::PlanBody> body = VerifyPlan(signed_plan, ground_key_);
  if (!body.ok()) return Reject(nullptr, 0, v1::UPLINK_REFUSAL_UNVERIFIED, body.status().message());
  const uint64_t sequence = body->sequence();
  if (sequence == 0) {
    return Reject(nullptr, 0, v1::UPLINK_REFUSAL_UNVERIFIED,
                  "sequence 0: plan sequences start at 1");
  }
  // Another rover's plan: its sequence is of that rover's series, not to be taken here.
  if (const std::string wrong = WrongRover(*body); !wrong.empty()) {
    return Reject(nullptr, sequence, v1::UPLINK_REFUSAL_WRONG_ROVER, wrong);
  }
  StatusOr<std::optional<StoredPlan>> existing = store_->FindPlan(sequence);
  StatusOr<uint64_t> highest = store_->HighestSequence();
  if (!existing.ok() || !highest.ok()) {
    return Reject(
        nullptr, sequence, v1::UPLINK_REFUSAL_STORAGE,
        "rover database: " + (existing.ok() ? highest.status() : existing.status()).message());
  }
  if (existing->has_value()) {
    return Reject(nullptr, sequence, v1::UPLINK_REFUSAL_REPLAY,
                  "replay: sequence " + std::to_string(sequence) + " was already received (" +
                      ToString((*existing)->state) + ")");
  }
  if (sequence < *highest) {
    return Reject(nullptr, sequence, v1::UPLINK_REFUSAL_OUT_OF_ORDER,
                  "out of order: sequence " + std::to_string(sequence) +
                      " is below the highest received, " + std::to_string(*highest));
  }

  StoredPlan plan;
  plan.sequence = sequence;
  plan.sol = body->sol();
  plan.plan_id = body->plan_id();
  plan.received_unix_ms = UnixMs();
  plan.signed_plan = signed_plan.SerializeAsString();
  std::vector<Eigen::VectorXd> poses;
  const int64_t sol = CurrentSol();
  if (body->sol() < sol) {
    return Reject(&plan, sequence, v1::UPLINK_REFUSAL_WRONG_SOL,
                  "wrong sol: the plan is for sol " + std::to_string(body->sol()) +
                      ", the rover is in sol " + std::to_string(sol));
  }
  if (body->sol() > sol + config_.plans.max_sols_ahead) {
    return Reject(&plan, sequence, v1::UPLINK_REFUSAL_WRONG_SOL,
                  "wrong sol: the plan is for sol " + std::to_string(body->sol()) +
                      ", more than plans.max_sols_ahead (" +
                      std::to_string(config_.plans.max_sols_ahead) + ") past the rover's sol " +
                      std::to_string(sol));
  }
  if (plan.received_unix_ms > body->expires_unix_ms()) {
    return Reject(&plan, sequence, v1::UPLINK_REFUSAL_EXPIRED,
                  "expired: valid until " + std::to_string(body->expires_unix_ms()) +
                      " ms (Unix), received at " + std::to_string(plan.received_unix_ms));
  }
  const Status checked = CheckStatic(*body, &poses);
  plan.poses_total = static_cast<int>(poses.size());
  if (!checked.ok()) {
    return Reject(&plan, sequence, v1::UPLINK_REFUSAL_FAULT_PROTECTION,
                  "fault protection: " + checked.message());
  }

  const Status stored = store_->InsertPlan(plan, {});
  if (!stored.ok()) {
    return Reject(nullptr, sequence, v1::UPLINK_REFUSAL_STORAGE,
                  "rover database: " + stored.message());
  }
  Wake();
  v1::UplinkReply reply;
  *reply.mutable_plan() = ToRecord(plan);
  return reply;
}

v1::RoverStatus Rover::GetStatus() {
  v1::RoverStatus status;
  {
    std::lock_guard lock(clock_mutex_);
    status.set_sol(clock_.CurrentSol());
    status.set_sol_length_ms(clock_.sol_length_ms());
    status.set_manual_sol_clock(clock_.manual());
  }
  {
    std::lock_guard lock(snapshot_mutex_);
    ToProto(snapshot_.q_measured, status.mutable_q_measured());
    status.set_controller_state(snapshot_.controller_state);
    status.set_fault(storage_fault_.empty() ? snapshot_.fault : storage_fault_);
  }
  if (auto cursor = store_->LastCursor(); cursor.ok()) status.set_last_cursor(*cursor);
  if (auto highest = store_->HighestSequence(); highest.ok()) status.set_highest_sequence(*highest);
  if (auto plans = store_->Plans(std::nullopt); plans.ok()) {
    for (const StoredPlan& plan : *plans) *status.add_plans() = ToRecord(plan);
  }
  return status;
}

StatusOr<v1::RoverStatus> Rover::AdvanceSol(int64_t sols) {
  if (sols < 1) return InvalidInput("sols: must be at least 1, got " + std::to_string(sols));
  {
    std::lock_guard lock(clock_mutex_);
    if (!clock_.manual()) {
      return NoSolution("the sol clock is automatic (sol.manual is false in the configuration)");
    }
    if (sols > kMaxSol - clock_.CurrentSol()) {
      return InvalidInput("sols: " + std::to_string(sols) + " would pass sol " +
                          std::to_string(kMaxSol) + ", the last the clock counts (now sol " +
                          std::to_string(clock_.CurrentSol()) + ")");
    }
    clock_.Advance(sols);
    VGM_RETURN_IF_ERROR(store_->SetValue("manual_sol", clock_.CurrentSol()));
  }
  Wake();
  return GetStatus();
}

StatusOr<std::vector<OutboxRecord>> Rover::OutboxAfter(uint64_t cursor, uint32_t limit) {
  return store_->OutboxAfter(cursor, limit);
}

void Rover::ExecutorLoop() {
  while (!stop_) {
    Step();
    FlushAllRefusals(true);
    std::unique_lock lock(wake_mutex_);
    wake_.wait_for(lock, std::chrono::milliseconds(config_.motion.idle_poll_ms),
                   [this] { return woken_; });
    woken_ = false;
  }
}

void Rover::Step() {
  const int64_t sol = CurrentSol();
  // The common case, nothing queued, costs one indexed query.
  StatusOr<std::vector<StoredPlan>> pending = store_->Plans(PlanState::kPending);
  // Nothing runs while a stop is owed (the link dropped mid-move) or the database refused.
  if ((pending.ok() && pending->empty()) || !StorageFault().empty() || stop_owed_) {
    PollController();
    return;
  }
  StatusOr<std::vector<StoredPlan>> plans = store_->Plans(std::nullopt);
  if (!plans.ok()) {
    std::cerr << "vgm-roverd: " << plans.status().message() << std::endl;
    return;
  }
  // The sol's one plan is the one that moved the arm (a clear-fault plan has no poses).
  const StoredPlan* ran = nullptr;
  for (const StoredPlan& plan : *plans) {
    if (plan.sol == sol && plan.poses_total > 0 &&
        (plan.state == PlanState::kExecuted || plan.state == PlanState::kAborted ||
         plan.state == PlanState::kExecuting)) {
      ran = &plan;
    }
  }
  uint64_t ran_sequence = ran ? ran->sequence : 0;
  bool executed_now = false;
  for (StoredPlan& plan : *plans) {
    if (plan.state != PlanState::kPending || stop_) continue;
    if (plan.sol < sol) {
      Finish(&plan, PlanState::kRejected,
             "expired: sol " + std::to_string(plan.sol) + " ended before the plan ran");
    } else if (plan.sol == sol && ran_sequence != 0 && plan.poses_total > 0) {
      Finish(&plan, PlanState::kRejected,
             "sol " + std::to_string(sol) + " already ran plan " + std::to_string(ran_sequence) +
                 ": at most one plan per sol");
    } else if (plan.sol == sol) {
      Execute(plan);
      executed_now = true;
      StatusOr<std::optional<StoredPlan>> after = store_->FindPlan(plan.sequence);
      if (after.ok() && after->has_value() && (*after)->state != PlanState::kRejected &&
          (*after)->poses_total > 0) {
        ran_sequence = plan.sequence;  // it moved the arm: the sol is used
      }
    }
  }
  if (!executed_now) PollController();
}

StatusOr<ControllerStatus> Rover::ReadController() {
  auto update = [this](const std::string& state, const std::string& fault,
                       const Eigen::VectorXd* q) {
    std::lock_guard lock(snapshot_mutex_);
    snapshot_.controller_state = state;
    snapshot_.fault = fault;
    if (q != nullptr) snapshot_.q_measured = *q;
  };
  if (controller_ == nullptr) {
    StatusOr<std::unique_ptr<ArmController>> connected = connect_();
    if (!connected.ok()) {
      update("unreachable", connected.status().message(), nullptr);
      return connected.status();
    }
    controller_ = std::move(*connected);
  }
  StatusOr<ControllerStatus> status = controller_->ReadStatus();
  if (!status.ok()) {
    controller_.reset();  // the driver has retried; the next call reconnects from scratch
    update("unreachable", status.status().message(), nullptr);
    return status.status();
  }
  update(
      ToString(status->state),
      status->fault == ControllerFault::kNone ? "" : "controller fault: " + ToString(status->fault),
      &status->q_measured);
  return status;
}

namespace {

// The controller's 16-bit sequence register never holds 0 (its "none yet").
uint16_t ControllerSequence(int64_t counter) { return static_cast<uint16_t>(counter % 65535 + 1); }

}  // namespace

StatusOr<uint16_t> Rover::NextCommandSequence(int64_t* counter) {
  VGM_ASSIGN_OR_RETURN(std::optional<int64_t> last, store_->GetValue("command_counter"));
  const int64_t next = last.value_or(0) + 1;
  // Stored before it is used: a restarted daemon never reuses a sequence the controller saw.
  VGM_RETURN_IF_ERROR(store_->SetValue("command_counter", next));
  if (counter != nullptr) *counter = next;
  return ControllerSequence(next);
}

std::string Rover::HaltAndDescribeLastCommand(const StoredPlan& plan) {
  const std::string pose =
      "pose " + std::to_string(plan.poses_done + 1) + " of " + std::to_string(plan.poses_total);
  StatusOr<std::optional<int64_t>> counter = store_->GetValue("command_counter");
  StatusOr<ControllerStatus> status = ReadController();
  if (!status.ok()) {
    StopArm();  // owed until the link is back
    return "the controller is unreachable (" + status.status().message() + "): whether " + pose +
           " was reached is unknown";
  }
  if (status->state == ControllerState::kMoving) StopArm();
  // NextCommandSequence stores each sequence before it is sent: the last one sent, or about to be.
  const auto last = counter.ok() && counter->has_value()
                        ? std::optional<uint16_t>(ControllerSequence(**counter))
                        : std::nullopt;
  StatusOr<std::optional<int64_t>> at_start = store_->GetValue("counter_at_plan_start");
  if (counter.ok() && at_start.ok() && at_start->has_value() &&
      counter->value_or(0) <= **at_start) {
    return "no command of this plan was sent: " + pose + " was not commanded";
  }
  if (!last || status->sequence != *last) {
    return "the controller never accepted the last command (it holds sequence " +
           std::to_string(status->sequence) + "): " + pose + " was not commanded";
  }
  // An arrival may be the move to the pose already recorded (killed before the next was sent):
  // the arm's position tells which of the two poses it went to.
  std::vector<Eigen::VectorXd> poses;
  if (StatusOr<std::optional<StoredPlan>> stored = store_->FindPlan(plan.sequence);
      stored.ok() && stored->has_value()) {
    v1::SignedPlan signed_plan;
    v1::PlanBody body;
    if (signed_plan.ParseFromString((*stored)->signed_plan) &&
        body.ParseFromString(signed_plan.body()))
      poses = Poses(body);
  }
  const auto next = static_cast<size_t>(plan.poses_done);
  if (status->state == ControllerState::kArrived && plan.poses_done > 0 && next < poses.size() &&
      status->q_measured.size() == poses[next].size() &&
      (status->q_measured - poses[next - 1]).norm() < (status->q_measured - poses[next]).norm()) {
    return "the arm is at pose " + std::to_string(plan.poses_done) + ", its last command: " + pose +
           " was not commanded";
  }
  // A move asked to end from given sides may go past its pose first: the last command may have
  // been to that point.
  StatusOr<std::optional<int64_t>> past = store_->GetValue("past_the_pose_counter");
  const bool to_past_point =
      past.ok() && past->has_value() && counter.ok() && counter->has_value() && **past == **counter;
  const std::string target =
      to_past_point ? "the point past " + pose + " that its approach goes through first" : pose;
  const std::string then = to_past_point ? "; " + pose + " was not commanded" : "";
  switch (status->state) {
    case ControllerState::kArrived:
      return "the controller had reached " + target +
             (to_past_point ? then : "; no reading or images of it were recorded");
    case ControllerState::kMoving:
      return "the arm was still moving to " + target + " and was halted short of it" + then;
    case ControllerState::kFault:
      return "the controller is in fault (" + ToString(status->fault) + ") on the way to " +
             target + then;
    case ControllerState::kIdle:
      break;
  }
  return "the arm is idle, its last command accepted: " + target + " was not reached" + then;
}

void Rover::StopArm() {
  // Owed until it is delivered: a controller without a comms watchdog keeps moving while the
  // link is down, so the stop goes out as soon as the link is back (PollController).
  stop_owed_ = true;
  if (controller_ == nullptr) {
    StatusOr<std::unique_ptr<ArmController>> connected = connect_();
    if (!connected.ok()) return;
    controller_ = std::move(*connected);
  }
  StatusOr<uint16_t> sequence = NextCommandSequence();
  if (!sequence.ok()) return;
  if (!controller_->Stop(*sequence).ok()) {
    controller_.reset();
    return;
  }
  stop_owed_ = false;
}

void Rover::NoteApproach(const Eigen::VectorXd& q_from, const Eigen::VectorXd& q_target) {
  if (approach_.size() != q_target.size()) approach_ = Eigen::VectorXd::Zero(q_target.size());
  if (q_from.size() != q_target.size()) return;  // a reading of another arm: no side known
  for (int j = 0; j < q_target.size(); ++j) {
    // A joint whose target is its reading did not move, and keeps its side.
    if (const double side = SideOfMove(q_from[j], q_target[j]); side != 0) approach_[j] = side;
  }
}

StatusOr<ControllerStatus> Rover::MoveTo(const Eigen::VectorXd& q, bool past_the_pose) {
  int64_t counter = 0;
  VGM_ASSIGN_OR_RETURN(const uint16_t sequence, NextCommandSequence(&counter));
  // Keyed by the command's counter, so that it speaks only of that command.
  if (past_the_pose) VGM_RETURN_IF_ERROR(store_->SetValue("past_the_pose_counter", counter));
  if (controller_ == nullptr) VGM_RETURN_IF_ERROR(ReadController().status());
  VGM_RETURN_IF_ERROR(controller_->Move(q, sequence));
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(config_.motion.move_timeout_ms);
  auto last_read = std::chrono::steady_clock::now();
  while (true) {
    std::this_thread::sleep_for(std::chrono::milliseconds(config_.motion.poll_ms));
    StatusOr<ControllerStatus> status = ReadController();
    if (!status.ok()) return Internal("link lost during the move: " + status.status().message());
    // The reads are the arm's supervision (and stroke the controller's comms watchdog): a gap of
    // more than stall_ms between two of them (the process stopped, starved or swapped out, in
    // the sleep or inside a read) left the arm unsupervised. Whatever it did meanwhile, the plan
    // does not go on from here; the caller stops the arm. The gap is measured from one read's
    // end to the next's, so a stall inside a read is not hidden, and the controller is read once
    // more for the report: a reply waiting in the socket through the stall is stale.
    const auto now = std::chrono::steady_clock::now();
    const auto gap_ms =
        std::chrono::duration_cast<std::chrono::milliseconds>(now - last_read).count();
    last_read = now;
    if (gap_ms > config_.motion.stall_ms) {
      StatusOr<ControllerStatus> after = ReadController();
      return Internal("the motion loop stalled for " + std::to_string(gap_ms) +
                      " ms (motion.stall_ms " + std::to_string(config_.motion.stall_ms) + ")" +
                      (after.ok()
                           ? "; the controller is " + ToString(after->state) +
                                 (after->fault == ControllerFault::kNone
                                      ? ""
                                      : " with fault " + ToString(after->fault))
                           : "; the controller is unreachable: " + after.status().message()));
    }
    if (status->sequence == sequence) {
      if (status->state == ControllerState::kArrived) break;
      if (status->InFault()) {
        return Internal("controller fault during the move: " + ToString(status->fault));
      }
      if (status->state == ControllerState::kIdle) {
        return Internal("the controller stopped the move before arrival");
      }
    }
    if (stop_) return Internal("daemon shut down during the move");
    if (std::chrono::steady_clock::now() > deadline) {
      return Internal("not arrived within " + std::to_string(config_.motion.move_timeout_ms) +
                      " ms" + (status->sequence == sequence ? "" : " (command not accepted)"));
    }
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(config_.motion.settle_ms));
  return ReadController();
}

void Rover::Finish(StoredPlan* plan, PlanState state, const std::string& reason,
                   std::vector<OutboxRecord> records) {
  plan->state = state;
  plan->reason = reason;
  plan->finished_unix_ms = UnixMs();
  records.push_back(OutcomeRecord(ToRecord(*plan)));
  std::cerr << "vgm-roverd: plan " << plan->sequence << " " << ToString(state)
            << (reason.empty() ? "" : ": " + reason) << std::endl;
  Record(*plan, records);
}

bool Rover::Record(const StoredPlan& plan, const std::vector<OutboxRecord>& records) {
  const Status stored = store_->UpdatePlan(plan, records);
  if (stored.ok()) return true;
  LatchStorageFault("plan " + std::to_string(plan.sequence) + " " + ToString(plan.state), stored);
  return false;
}

void Rover::LatchStorageFault(const std::string& what, const Status& refused) {
  const std::string fault = "rover database refused " + what + ": " + refused.message() +
                            "; no plan runs until the daemon restarts";
  std::cerr << "vgm-roverd: " << fault << std::endl;
  std::lock_guard lock(snapshot_mutex_);
  if (storage_fault_.empty()) storage_fault_ = fault;
}

std::string Rover::StorageFault() {
  std::lock_guard lock(snapshot_mutex_);
  return storage_fault_;
}

void Rover::PollController() {
  // ReadController has put the controller's state, or why it could not be read, into the
  // snapshot GetStatus reports: nothing more to do with the result here.
  const StatusOr<ControllerStatus> polled = ReadController();
  if (polled.ok() && stop_owed_) {
    StopArm();
    if (!stop_owed_)
      std::cerr << "vgm-roverd: link back: sent the stop owed since it dropped" << std::endl;
  }
}

void Rover::Execute(StoredPlan plan) {
  v1::SignedPlan signed_plan;
  // Verified again from the stored bytes: what runs is exactly what was signed. (Plans()
  // lists rows without them.)
  StatusOr<std::optional<StoredPlan>> stored = store_->FindPlan(plan.sequence);
  const std::string bytes =
      stored.ok() && stored->has_value() ? (*stored)->signed_plan : std::string();
  StatusOr<v1::PlanBody> body =
      signed_plan.ParseFromString(bytes) && !bytes.empty()
          ? VerifyPlan(signed_plan, ground_key_)
          : StatusOr<v1::PlanBody>(InvalidInput("unreadable stored plan"));
  if (!body.ok()) {
    Finish(&plan, PlanState::kRejected, "stored plan: " + body.status().message());
    return;
  }
  if (const std::string wrong = WrongRover(*body); !wrong.empty()) {  // reconfigured since
    Finish(&plan, PlanState::kRejected, wrong);
    return;
  }
  if (UnixMs() > body->expires_unix_ms()) {
    Finish(&plan, PlanState::kRejected,
           "expired: valid until " + std::to_string(body->expires_unix_ms()) +
               " ms (Unix), not started");
    return;
  }
  StatusOr<ControllerStatus> status = ReadController();
  if (!status.ok()) {
    Finish(&plan, PlanState::kRejected, "controller: " + status.status().message());
    return;
  }
  if (body->has_clear_fault()) {
    ClearControllerFault(&plan, *status);
    return;
  }
  if (status->InFault()) {
    Finish(&plan, PlanState::kRejected,
           "the controller reports a fault: " + ToString(status->fault) + " (state " +
               ToString(status->state) + "); a clear-fault plan clears it");
    return;
  }
  if (status->state == ControllerState::kMoving) {
    Finish(&plan, PlanState::kRejected, "the controller is moving");
    return;
  }
  const std::vector<Eigen::VectorXd> poses = Poses(*body);
  // A move asked to end from given sides may first go past its target.
  const std::vector<Eigen::VectorXd> legs =
      body->has_move() ? ApproachLegs(status->q_measured, poses.front(), RequestedApproach(*body),
                                      approach_, config_.motion.approach_overshoot_rad)
                       : std::vector<Eigen::VectorXd>{};
  if (Status checked = protection_.CheckPath(status->q_measured, legs.empty() ? poses : legs);
      !checked.ok()) {
    Finish(&plan, PlanState::kRejected, "fault protection: " + checked.message());
    return;
  }

  // Where this plan's commands begin: after a restart, a command counter no further than this
  // means none of them was sent (the controller's last acceptance is an earlier plan's).
  StatusOr<std::optional<int64_t>> counter = store_->GetValue("command_counter");
  if (!counter.ok() || !store_->SetValue("counter_at_plan_start", counter->value_or(0)).ok()) {
    Finish(&plan, PlanState::kRejected, "rover database: cannot record the command counter");
    return;
  }
  plan.state = PlanState::kExecuting;
  plan.started_unix_ms = UnixMs();
  if (!Record(plan, {})) return;  // not marked executing: never moved
  const bool capture = Captures(*body);
  int64_t image_bytes = 0;  // this plan's so far
  Eigen::VectorXd q_from = status->q_measured;
  for (size_t i = 0; i < poses.size(); ++i) {
    const std::string at = "pose " + std::to_string(i) + " of " + std::to_string(poses.size());
    if (stop_) {
      Finish(&plan, PlanState::kAborted, "daemon shut down before " + at);
      return;
    }
    // A plan belongs to its sol: the next one may bring another plan.
    if (const int64_t now = CurrentSol(); now != plan.sol) {
      Finish(&plan, PlanState::kAborted,
             "sol " + std::to_string(plan.sol) + " ended (now sol " + std::to_string(now) +
                 ") before " + at);
      return;
    }
    const std::vector<Eigen::VectorXd> way = legs.empty() ? std::vector{poses[i]} : legs;
    StatusOr<ControllerStatus> reached = MoveTo(way.front(), way.size() > 1);
    for (size_t leg = 1; leg < way.size() && reached.ok(); ++leg) {
      NoteApproach(q_from, way[leg - 1]);
      q_from = reached->q_measured;
      reached = MoveTo(way[leg], leg + 1 < way.size());
    }
    if (!reached.ok()) {
      StopArm();
      approach_.resize(0);  // stopped somewhere on the way: no side is known
      Finish(&plan, PlanState::kAborted, at + ": " + reached.status().message());
      return;
    }
    NoteApproach(q_from, poses[i]);
    q_from = reached->q_measured;
    v1::JointReading reading;
    reading.set_plan_sequence(plan.sequence);
    reading.set_pose_index(static_cast<int>(i));
    ToProto(poses[i], reading.mutable_q_commanded());
    ToProto(reached->q_measured, reading.mutable_q_measured());
    reading.set_unix_ms(UnixMs());
    for (int j = 0; j < approach_.size(); ++j) {
      reading.add_approach(static_cast<int32_t>(approach_[j]));
    }
    std::vector<OutboxRecord> records = {{.kind = "reading",
                                          .plan_sequence = plan.sequence,
                                          .pose_index = static_cast<int>(i),
                                          .camera = "",
                                          .payload = reading.SerializeAsString()}};
    if (capture) {
      StatusOr<StereoFrame> frame = camera_->Capture();
      if (!frame.ok()) {
        Finish(&plan, PlanState::kAborted, at + ": camera: " + frame.status().message(),
               std::move(records));
        return;
      }
      image_bytes += static_cast<int64_t>(frame->left_png.size() + frame->right_png.size());
      if (image_bytes > config_.plans.max_image_bytes) {
        Finish(&plan, PlanState::kAborted,
               at + ": its images would pass plans.max_image_bytes (" +
                   std::to_string(config_.plans.max_image_bytes) + " bytes)",
               std::move(records));
        return;
      }
      for (auto [camera, png] :
           {std::pair{"left", &frame->left_png}, {"right", &frame->right_png}}) {
        records.push_back({.kind = "image",
                           .plan_sequence = plan.sequence,
                           .pose_index = static_cast<int>(i),
                           .camera = camera,
                           .payload = std::move(*png)});
      }
    }
    plan.poses_done = static_cast<int>(i + 1);
    if (i + 1 == poses.size()) {
      Finish(&plan, PlanState::kExecuted, "", std::move(records));
      return;
    }
    if (!Record(plan, records)) {
      StopArm();
      return;  // the storage fault is latched; the restart marks the plan aborted
    }
  }
}

void Rover::ClearControllerFault(StoredPlan* plan, const ControllerStatus& status) {
  if (!status.InFault()) {
    Finish(plan, PlanState::kExecuted,
           "no fault to clear: the controller is " + ToString(status.state));
    return;
  }
  const std::string fault = ToString(status.fault);
  StatusOr<uint16_t> sequence = NextCommandSequence();
  const Status cleared = sequence.ok() ? controller_->ClearFault(*sequence) : sequence.status();
  StatusOr<ControllerStatus> after =
      cleared.ok() ? ReadController() : StatusOr<ControllerStatus>(cleared);
  if (!after.ok()) {
    Finish(plan, PlanState::kAborted, "clearing the fault: " + after.status().message());
  } else if (after->InFault()) {
    Finish(plan, PlanState::kAborted, "the controller still reports " + ToString(after->fault));
  } else {
    Finish(plan, PlanState::kExecuted, "cleared: " + fault);
  }
}

StatusOr<SolClock> MakeSolClock(const SolConfig& config, RoverStore& store) {
  if (config.manual) {
    VGM_ASSIGN_OR_RETURN(std::optional<int64_t> sol, store.GetValue("manual_sol"));
    return SolClock::Manual(sol.value_or(config.first_sol), config.length_ms);
  }
  int64_t epoch = config.epoch_unix_ms;
  if (epoch == 0) {
    VGM_ASSIGN_OR_RETURN(std::optional<int64_t> stored, store.GetValue("epoch_unix_ms"));
    epoch = stored.value_or(UnixMs());
    if (!stored) VGM_RETURN_IF_ERROR(store.SetValue("epoch_unix_ms", epoch));
  }
  return SolClock::Automatic(epoch, config.length_ms, config.first_sol, UnixMs);
}

}  // namespace vgm
