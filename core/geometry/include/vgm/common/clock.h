// Wall-clock time as vgm records it: milliseconds (or microseconds) since the Unix epoch, and the
// deadline `timeout_ms` from now that every RPC carries. Intervals are measured on the steady
// clock.
#pragma once

#include <chrono>
#include <cstdint>

namespace vgm {

inline int64_t UnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

inline int64_t UnixUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

inline std::chrono::system_clock::time_point DeadlineAfterMs(int64_t timeout_ms) {
  return std::chrono::system_clock::now() + std::chrono::milliseconds(timeout_ms);
}

}  // namespace vgm
