#include "vgm/server/heavy_work.h"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

namespace vgm {
namespace {

std::chrono::system_clock::time_point In(int ms) {
  return std::chrono::system_clock::now() + std::chrono::milliseconds(ms);
}

TEST(HeavyWork, NoMoreThanItsSlotsComputeAtOnce) {
  HeavyWork heavy(2);
  std::atomic<int> running{0}, most{0};
  std::vector<std::thread> calls;
  for (int i = 0; i < 16; ++i) {
    calls.emplace_back([&] {
      const auto slot = heavy.Acquire(In(10000));
      ASSERT_TRUE(slot.has_value());
      const int now = ++running;
      for (int seen = most; now > seen && !most.compare_exchange_weak(seen, now);) {
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      --running;
    });
  }
  for (std::thread& t : calls) t.join();
  EXPECT_EQ(most, 2);
}

TEST(HeavyWork, AWaitEndsAtTheCallsDeadlineAndAFreedSlotIsTakenAgain) {
  HeavyWork heavy(1);
  {
    const auto held = heavy.Acquire(In(1000));
    ASSERT_TRUE(held.has_value());
    const auto start = std::chrono::steady_clock::now();
    EXPECT_FALSE(heavy.Acquire(In(100)).has_value());
    EXPECT_GE(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(90));
  }
  EXPECT_TRUE(heavy.Acquire(In(100)).has_value());  // released with `held`
  EXPECT_GE(HeavyWork::DefaultSlots(), 1);
}

}  // namespace
}  // namespace vgm
