// The image chunk sizes of vgm.v1's Downlink (docs/rover.md): one definition for the rover that
// serves them, the ground that asks for them and both configurations.
#pragma once

#include <cstdint>

namespace vgm::rpc {

inline constexpr uint32_t kMinChunkBytes = 1024;
inline constexpr uint32_t kMaxChunkBytes = 4u << 20;  // no message over a few MiB
inline constexpr uint32_t kDefaultChunkBytes = 64 * 1024;

}  // namespace vgm::rpc
