#include "vgm/common/plan_state.h"

#include <array>
#include <utility>

namespace vgm {
namespace {

constexpr std::array<std::pair<PlanState, std::string_view>, 7> kNames = {{
    {PlanState::kPending, "pending"},
    {PlanState::kExecuting, "executing"},
    {PlanState::kExecuted, "executed"},
    {PlanState::kRejected, "rejected"},
    {PlanState::kAborted, "aborted"},
    {PlanState::kSigned, "signed"},
    {PlanState::kUplinked, "uplinked"},
}};

}  // namespace

std::string ToString(PlanState state) {
  for (const auto& [value, name] : kNames) {
    if (value == state) return std::string(name);
  }
  return "unknown (" + std::to_string(static_cast<int>(state)) + ")";
}

std::optional<PlanState> ParsePlanState(std::string_view name) {
  for (const auto& [value, text] : kNames) {
    if (text == name) return value;
  }
  return std::nullopt;
}

std::optional<PlanState> RoverPlanState(int number) {
  if (number < static_cast<int>(PlanState::kPending) ||
      number > static_cast<int>(PlanState::kAborted)) {
    return std::nullopt;
  }
  return static_cast<PlanState>(number);
}

bool IsFinal(PlanState state) {
  return state == PlanState::kExecuted || state == PlanState::kRejected ||
         state == PlanState::kAborted;
}

}  // namespace vgm
