#include "vgm/testbed/joint_simulator.h"

#include <algorithm>

#include "vgm/common/clock.h"

namespace vgm {

JointSimulator::JointSimulator(SimulatedTruth truth, JointMotionOptions options)
    : truth_(std::move(truth)), options_(options), rng_(options.seed) {
  VGM_CHECK(options_.joint_speed > 0);
  q_motor_ = truth_.stow();
  q_start_ = q_end_ = q_motor_;
  approach_ = Eigen::VectorXd::Zero(q_motor_.size());
  status_.q_measured = truth_.Settle(q_motor_, approach_).q_reported;
}

int JointSimulator::NumJoints() const { return static_cast<int>(truth_.stow().size()); }

void JointSimulator::AdvanceLocked(Clock::time_point now) {
  if (status_.state != ControllerState::kMoving) return;
  const double t = std::chrono::duration<double>(now - move_start_).count();
  if (t >= move_duration_s_) {
    q_motor_ = q_end_;
    status_.state = ControllerState::kArrived;
  } else {
    q_motor_ = q_start_ + (t / move_duration_s_) * (q_end_ - q_start_);
  }
  status_.q_measured = truth_.Settle(q_motor_, approach_).q_reported;
}

void JointSimulator::Command(ControllerCommand command, uint16_t sequence,
                             const Eigen::VectorXd& q_target) {
  std::lock_guard lock(mutex_);
  const auto now = Clock::now();
  AdvanceLocked(now);
  // A move repeated with the sequence accepted last is a retried write whose reply was lost: it
  // must not start a second motion. A stop and a clear-fault act whatever the sequence register
  // says: they are safe to repeat, and a stop is never ignored.
  if (command == ControllerCommand::kMove && accepted_any_ && sequence == status_.sequence) return;
  accepted_any_ = true;
  status_.sequence = sequence;
  switch (command) {
    case ControllerCommand::kIdle:
      return;
    case ControllerCommand::kMove: {
      if (status_.state == ControllerState::kFault) return;  // cleared first, explicitly
      const ArmModel& arm = truth_.truth().arm;
      if (q_target.size() != NumJoints()) {
        status_.state = ControllerState::kFault;
        status_.fault = ControllerFault::kBadCommand;
        return;
      }
      for (int i = 0; i < NumJoints(); ++i) {
        if (!(q_target[i] >= arm.joints[i].min && q_target[i] <= arm.joints[i].max)) {
          status_.state = ControllerState::kFault;
          status_.fault = ControllerFault::kJointLimit;
          return;
        }
      }
      q_start_ = q_motor_;
      // The trajectory generator's occasional error, drawn as the truth's own execution does.
      q_end_ = truth_.Execute(q_target, rng_).q_motor;
      for (int i = 0; i < NumJoints(); ++i) {
        q_end_[i] = std::clamp(q_end_[i], arm.joints[i].min, arm.joints[i].max);
        const double delta = q_end_[i] - q_start_[i];
        if (delta != 0) approach_[i] = delta > 0 ? 1.0 : -1.0;
      }
      move_duration_s_ = (q_end_ - q_start_).cwiseAbs().maxCoeff() / options_.joint_speed;
      move_start_ = now;
      status_.state = ControllerState::kMoving;
      ++moves_started_;
      last_move_start_unix_us_ = UnixUs();
      AdvanceLocked(now);
      return;
    }
    case ControllerCommand::kStop:
      if (status_.state == ControllerState::kMoving) status_.state = ControllerState::kIdle;
      return;
    case ControllerCommand::kClearFault:
      if (status_.state == ControllerState::kFault) {
        status_.state = ControllerState::kIdle;
        status_.fault = ControllerFault::kNone;
      }
      return;
  }
  status_.state = ControllerState::kFault;
  status_.fault = ControllerFault::kBadCommand;
}

void JointSimulator::Estop() {
  std::lock_guard lock(mutex_);
  AdvanceLocked(Clock::now());
  status_.state = ControllerState::kFault;
  status_.fault = ControllerFault::kEstop;
}

ControllerStatus JointSimulator::Status() {
  std::lock_guard lock(mutex_);
  AdvanceLocked(Clock::now());
  return status_;
}

Execution JointSimulator::Truth() {
  std::lock_guard lock(mutex_);
  AdvanceLocked(Clock::now());
  return truth_.Settle(q_motor_, approach_);
}

uint64_t JointSimulator::moves_started() {
  std::lock_guard lock(mutex_);
  return moves_started_;
}

int64_t JointSimulator::last_move_start_unix_us() {
  std::lock_guard lock(mutex_);
  return last_move_start_unix_us_;
}

namespace {

class SimulatedArmController final : public ArmController {
 public:
  explicit SimulatedArmController(std::shared_ptr<JointSimulator> sim) : sim_(std::move(sim)) {}
  int NumJoints() const override { return sim_->NumJoints(); }
  StatusOr<ControllerStatus> ReadStatus() override { return sim_->Status(); }
  Status Move(const Eigen::VectorXd& q_target, uint16_t sequence) override {
    sim_->Command(ControllerCommand::kMove, sequence, q_target);
    return Status::Ok();
  }
  Status Stop(uint16_t sequence) override {
    sim_->Command(ControllerCommand::kStop, sequence, {});
    return Status::Ok();
  }
  Status ClearFault(uint16_t sequence) override {
    sim_->Command(ControllerCommand::kClearFault, sequence, {});
    return Status::Ok();
  }

 private:
  std::shared_ptr<JointSimulator> sim_;
};

}  // namespace

std::unique_ptr<ArmController> MakeSimulatedArmController(std::shared_ptr<JointSimulator> sim) {
  return std::make_unique<SimulatedArmController>(std::move(sim));
}

}  // namespace vgm
