// The ground's expensive calls (proposals, stereo matching, a sync's downlink and detection)
// share a few slots, so that however many arrive at once, cheap calls (status, lists, the
// timeline) keep a core: the rest wait for a slot, each until its own deadline.
#pragma once

#include <chrono>
#include <optional>
#include <semaphore>

namespace vgm {

class HeavyWork {
 public:
  // slots: how many compute at once (at least 1).
  explicit HeavyWork(int slots);
  int slots() const { return slots_; }

  // Held while the call computes.
  class Slot {
   public:
    explicit Slot(HeavyWork* owner) : owner_(owner) {}
    Slot(Slot&& other) noexcept : owner_(other.owner_) { other.owner_ = nullptr; }
    Slot(const Slot&) = delete;
    Slot& operator=(const Slot&) = delete;
    Slot& operator=(Slot&&) = delete;
    ~Slot() {
      if (owner_ != nullptr) owner_->free_.release();
    }

   private:
    HeavyWork* owner_;
  };

  // A slot, or nothing when none freed before `deadline`.
  std::optional<Slot> Acquire(std::chrono::system_clock::time_point deadline);

  // The default: every core but one, at least one.
  static int DefaultSlots();

 private:
  const int slots_;
  std::counting_semaphore<1 << 16> free_;
};

}  // namespace vgm
