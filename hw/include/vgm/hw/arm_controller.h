// The rover's joint controllers as the daemon sees them (docs/interfaces.md §7): an interface with
// a Modbus TCP driver and an in-process simulated twin, so the daemon's logic is the same for both.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "vgm/common/status.h"

namespace vgm {

enum class ControllerState : uint16_t { kIdle = 0, kMoving = 1, kArrived = 2, kFault = 3 };
enum class ControllerFault : uint16_t {
  kNone = 0,
  kJointLimit = 1,
  kStall = 2,
  kBadCommand = 3,
  kEstop = 4,
};
enum class ControllerCommand : uint16_t { kIdle = 0, kMove = 1, kStop = 2, kClearFault = 3 };

std::string ToString(ControllerState state);
std::string ToString(ControllerFault fault);

struct ControllerStatus {
  ControllerState state = ControllerState::kIdle;
  uint16_t sequence = 0;  // of the command last accepted
  ControllerFault fault = ControllerFault::kNone;
  Eigen::VectorXd q_measured;  // rad, encoder

  // In fault by either register: a controller may report a fault code with its state idle, and
  // that is a fault too (nothing moves on it, and a clear is not done until both are clear).
  bool InFault() const {
    return state == ControllerState::kFault || fault != ControllerFault::kNone;
  }
};

// Not thread-safe: one controller object per thread (a Modbus context is not shareable).
class ArmController {
 public:
  virtual ~ArmController() = default;
  virtual int NumJoints() const = 0;
  virtual StatusOr<ControllerStatus> ReadStatus() = 0;
  // A move is idempotent per sequence number: the controller ignores a move repeating the
  // sequence it accepted last, so a write retried after a lost reply cannot start a second
  // motion. Stop and clear-fault act whatever the sequence (docs/interfaces.md §7).
  virtual Status Move(const Eigen::VectorXd& q_target, uint16_t sequence) = 0;
  virtual Status Stop(uint16_t sequence) = 0;
  virtual Status ClearFault(uint16_t sequence) = 0;
};

}  // namespace vgm
