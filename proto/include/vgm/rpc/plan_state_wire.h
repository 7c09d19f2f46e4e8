// PlanState on the wire: the rover's five states are vgm.v1.PlanState's numbers.
#pragma once

#include "vgm/common/plan_state.h"
#include "vgm/common/status.h"
#include "vgm/v1/rover.pb.h"

namespace vgm::rpc {

static_assert(static_cast<int>(PlanState::kPending) == v1::PLAN_STATE_PENDING &&
              static_cast<int>(PlanState::kExecuting) == v1::PLAN_STATE_EXECUTING &&
              static_cast<int>(PlanState::kExecuted) == v1::PLAN_STATE_EXECUTED &&
              static_cast<int>(PlanState::kRejected) == v1::PLAN_STATE_REJECTED &&
              static_cast<int>(PlanState::kAborted) == v1::PLAN_STATE_ABORTED);

// Only the rover's states travel: the ground's own (signed, uplinked) never leave the ground.
inline v1::PlanState ToWire(PlanState state) {
  VGM_CHECK(RoverPlanState(static_cast<int>(state)).has_value());
  return static_cast<v1::PlanState>(state);
}

// A state vgm.v1 does not define is the sender's error (a newer rover): said, not guessed at.
inline StatusOr<PlanState> FromWire(const v1::PlanRecord& record) {
  const std::optional<PlanState> state = RoverPlanState(record.state());
  if (!state) {
    return Internal("the rover reported plan " + std::to_string(record.sequence()) + " in state " +
                    std::to_string(record.state()) + ", which vgm.v1 does not define");
  }
  return *state;
}

}  // namespace vgm::rpc
