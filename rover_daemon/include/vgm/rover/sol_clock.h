// Rover time in sols. A real sol is 88 775 s; the length is configurable down to seconds for
// demos and tests, and a manual clock advances only when told (by the ground, in tests).
#pragma once

#include <cstdint>
#include <functional>

namespace vgm {

inline constexpr int64_t kMarsSolMs = 88'775'000;
// The last sol a clock counts to (2.8 million years of sols): every sol sum stays far from
// overflowing, whatever AdvanceSol or a plan asks.
inline constexpr int64_t kMaxSol = 1'000'000'000;

class SolClock {
 public:
  // Automatic: sol = first_sol + floor((now - epoch) / sol_length).
  static SolClock Automatic(int64_t epoch_unix_ms, int64_t sol_length_ms, int64_t first_sol,
                            std::function<int64_t()> now_unix_ms);
  // Manual: sol stays at `sol` until Advance.
  static SolClock Manual(int64_t sol, int64_t sol_length_ms);

  bool manual() const { return manual_; }
  int64_t sol_length_ms() const { return sol_length_ms_; }
  int64_t CurrentSol() const;
  // Manual clocks only.
  void Advance(int64_t sols);

 private:
  bool manual_ = false;
  int64_t epoch_unix_ms_ = 0;
  int64_t sol_length_ms_ = kMarsSolMs;
  int64_t first_sol_ = 0;
  int64_t manual_sol_ = 0;
  std::function<int64_t()> now_unix_ms_;
};

}  // namespace vgm
