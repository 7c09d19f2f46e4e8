#include "vgm/server/heavy_work.h"

#include <algorithm>
#include <thread>

#include "vgm/common/status.h"

namespace vgm {

HeavyWork::HeavyWork(int slots) : slots_(slots), free_(slots) { VGM_CHECK(slots >= 1); }

std::optional<HeavyWork::Slot> HeavyWork::Acquire(std::chrono::system_clock::time_point deadline) {
  if (!free_.try_acquire_until(deadline)) return std::nullopt;
  return Slot(this);
}

int HeavyWork::DefaultSlots() {
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()) - 1);
}

}  // namespace vgm
