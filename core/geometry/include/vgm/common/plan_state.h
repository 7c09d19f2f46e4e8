// A plan's state, one definition for the rover's queue and the ground's plan table. The rover's
// five states have vgm.v1.PlanState's numbers (the wire form); the ground adds the two before the
// rover has acknowledged a plan. Stored as the number on the rover and as the name on the ground.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace vgm {

enum class PlanState {
  kPending = 1,    // verified and queued for its sol
  kExecuting = 2,  // the arm may be moving
  kExecuted = 3,   // every pose reached (and imaged)
  kRejected = 4,   // never moved the arm; the reason says why
  kAborted = 5,    // started, then stopped; never resumed
  kSigned = 6,     // ground only: approved and signed, not yet acknowledged by the rover
  kUplinked = 7,   // ground only: the rover said it already holds it (a lost reply)
};

// "pending", "executing", "executed", "rejected", "aborted", "signed", "uplinked".
std::string ToString(PlanState state);
std::optional<PlanState> ParsePlanState(std::string_view name);
// The rover's states by their number (1..5, vgm.v1.PlanState's); nothing for any other.
std::optional<PlanState> RoverPlanState(int number);
// Executed, rejected or aborted: the plan's one outcome is known and nothing more will happen.
bool IsFinal(PlanState state);

}  // namespace vgm
