// docs/interfaces.md §7, the register map both the driver and the simulated controller speak.
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>

namespace vgm::modbus_map {

inline constexpr int kUnitId = 1;
// Holding registers.
inline constexpr int kCommand = 0;
inline constexpr int kCommandSequence = 1;
inline constexpr int kTargetBase = 10;  // joint i at kTargetBase + 2 i (two registers)
// Input registers.
inline constexpr int kState = 0;
inline constexpr int kAcceptedSequence = 1;
inline constexpr int kFault = 2;
inline constexpr int kNumJoints = 3;
inline constexpr int kMeasuredBase = 10;  // joint i at kMeasuredBase + 2 i
inline constexpr int kMaxJoints = 16;
inline constexpr int kRegisterCount = kTargetBase + 2 * kMaxJoints;

// A 32-bit signed micro-radian value, high word first. Angles that do not fit (|q| > 2147 rad)
// are refused rather than wrapped.
inline std::optional<int32_t> ToMicroRad(double q_rad) {
  const double micro = std::round(q_rad * 1e6);
  if (!std::isfinite(micro) || micro > 2147483647.0 || micro < -2147483648.0) return std::nullopt;
  return static_cast<int32_t>(micro);
}
inline void EncodeMicroRad(int32_t value, uint16_t* registers) {
  const auto bits = static_cast<uint32_t>(value);
  registers[0] = static_cast<uint16_t>(bits >> 16);
  registers[1] = static_cast<uint16_t>(bits & 0xFFFFu);
}
inline double DecodeRad(const uint16_t* registers) {
  const uint32_t bits = (uint32_t{registers[0]} << 16) | registers[1];
  return static_cast<int32_t>(bits) * 1e-6;
}

}  // namespace vgm::modbus_map
