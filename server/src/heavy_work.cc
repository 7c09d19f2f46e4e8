#include "vgm/server/heavy_work.h"

#include <algorithm>
#include <thread>

#include "vgm/common/status.h"

namespace vgm {

HeavyWork::HeavyWork(int slots) : slots_(slots), free_(slots) { VGM_CHECK(slots >= 1); }

std::optional<HeavyWork::Slot> HeavyWork::Acquire(std::chrono::system_clock::time_point deadline) {
  std::unique_lock lock(mutex_);
  if (!freed_.wait_until(lock, deadline, [this] { return free_ > 0; })) return std::nullopt;
  --free_;
  return Slot(this);
}

void HeavyWork::Release() {
  {
    std::lock_guard lock(mutex_);
    ++free_;
  }
  freed_.notify_one();
}

int HeavyWork::DefaultSlots() {
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()) - 1);
}

}  // namespace vgm
