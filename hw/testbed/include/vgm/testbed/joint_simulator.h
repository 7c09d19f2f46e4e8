// The simulated joints behind the §7 controller: motion over time from a simulated truth
// (encoder quantisation, backlash by approach direction, gravity droop, trajectory errors).
// Thread-safe: the Modbus server, the cameras and the tests read it from their own threads.
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <random>

#include "vgm/hw/arm_controller.h"
#include "vgm/sim/simulated_truth.h"

namespace vgm {

struct JointMotionOptions {
  double joint_speed = 0.5;  // rad/s of the joint that moves farthest; the others keep pace
  uint64_t seed = 1;         // trajectory errors
};

class JointSimulator {
 public:
  using Clock = std::chrono::steady_clock;

  // Starts at the truth's stow pose, idle.
  JointSimulator(SimulatedTruth truth, JointMotionOptions options);

  int NumJoints() const;
  const SimulatedTruth& truth() const { return truth_; }

  // Moves every joint along a straight line in joint space, all arriving together, at the
  // configured speed; the motion advances with the clock whenever the simulator is asked.
  void Command(ControllerCommand command, uint16_t sequence, const Eigen::VectorXd& q_target);
  // What a comms watchdog or an emergency stop does: halt where the arm is, fault 4.
  void Estop();

  ControllerStatus Status();
  Execution Truth();  // the true state now (link angles, tool position)
  uint64_t moves_started();
  int64_t last_move_start_unix_us();  // 0 before the first motion

 private:
  void AdvanceLocked(Clock::time_point now);

  const SimulatedTruth truth_;
  const JointMotionOptions options_;
  std::mutex mutex_;
  std::mt19937_64 rng_;
  ControllerStatus status_;
  bool accepted_any_ = false;
  Eigen::VectorXd q_motor_, q_start_, q_end_, approach_;
  Clock::time_point move_start_;
  double move_duration_s_ = 0;
  uint64_t moves_started_ = 0;
  int64_t last_move_start_unix_us_ = 0;
};

// The in-process twin of a controller: the ArmController interface straight onto a simulator.
std::unique_ptr<ArmController> MakeSimulatedArmController(std::shared_ptr<JointSimulator> sim);

}  // namespace vgm
