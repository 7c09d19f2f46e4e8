#include "vgm/rover/sol_clock.h"

#include "vgm/common/status.h"

namespace vgm {

SolClock SolClock::Automatic(int64_t epoch_unix_ms, int64_t sol_length_ms, int64_t first_sol,
                             std::function<int64_t()> now_unix_ms) {
  VGM_CHECK(sol_length_ms > 0);
  SolClock clock;
  clock.epoch_unix_ms_ = epoch_unix_ms;
  clock.sol_length_ms_ = sol_length_ms;
  clock.first_sol_ = first_sol;
  clock.now_unix_ms_ = std::move(now_unix_ms);
  return clock;
}

SolClock SolClock::Manual(int64_t sol, int64_t sol_length_ms) {
  VGM_CHECK(sol_length_ms > 0);
  SolClock clock;
  clock.manual_ = true;
  clock.manual_sol_ = sol;
  clock.sol_length_ms_ = sol_length_ms;
  return clock;
}

int64_t SolClock::CurrentSol() const {
  if (manual_) return manual_sol_;
  const int64_t elapsed = now_unix_ms_() - epoch_unix_ms_;
  // Floor division: before the epoch is an earlier sol, not sol 0.
  const int64_t sols =
      elapsed >= 0 ? elapsed / sol_length_ms_ : -((-elapsed + sol_length_ms_ - 1) / sol_length_ms_);
  return first_sol_ + sols;
}

void SolClock::Advance(int64_t sols) {
  VGM_CHECK(manual_ && sols >= 0);
  manual_sol_ += sols;
}

}  // namespace vgm
