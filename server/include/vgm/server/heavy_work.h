// The ground's expensive calls (proposals, stereo matching, a sync's downlink and detection)
// share a few slots, so that however many arrive at once, cheap calls (status, lists, the
// timeline) keep a core: the rest wait for a slot, each until its own deadline.
#pragma once

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>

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
      if (owner_ != nullptr) owner_->Release();
    }

   private:
    HeavyWork* owner_;
  };

  // A slot, or nothing when none freed before `deadline`.
  std::optional<Slot> Acquire(std::chrono::system_clock::time_point deadline);

  // The default: every core but one, at least one.
  static int DefaultSlots();

 private:
  void Release();

  const int slots_;
  std::mutex mutex_;
  std::condition_variable freed_;
  int free_;
};

}  // namespace vgm
