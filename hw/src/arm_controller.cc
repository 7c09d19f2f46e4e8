#include "vgm/hw/arm_controller.h"

namespace vgm {

std::string ToString(ControllerState state) {
  switch (state) {
    case ControllerState::kIdle:
      return "idle";
    case ControllerState::kMoving:
      return "moving";
    case ControllerState::kArrived:
      return "arrived";
    case ControllerState::kFault:
      return "fault";
  }
  return "state " + std::to_string(static_cast<int>(state));
}

std::string ToString(ControllerFault fault) {
  switch (fault) {
    case ControllerFault::kNone:
      return "none";
    case ControllerFault::kJointLimit:
      return "joint limit";
    case ControllerFault::kStall:
      return "stall";
    case ControllerFault::kBadCommand:
      return "bad command";
    case ControllerFault::kEstop:
      return "estop";
  }
  return "fault " + std::to_string(static_cast<int>(fault));
}

}  // namespace vgm
