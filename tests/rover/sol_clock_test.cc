#include "vgm/rover/sol_clock.h"

#include <gtest/gtest.h>

namespace vgm {
namespace {

TEST(SolClock, CountsWholeSolsFromTheEpoch) {
  int64_t now = 1'000'000;
  const SolClock clock = SolClock::Automatic(1'000'000, kMarsSolMs, 10, [&now] { return now; });
  EXPECT_EQ(clock.CurrentSol(), 10);
  now += kMarsSolMs - 1;
  EXPECT_EQ(clock.CurrentSol(), 10);
  now += 1;
  EXPECT_EQ(clock.CurrentSol(), 11);
  now = 1'000'000 - 1;  // just before the epoch: the sol before, not the same one
  EXPECT_EQ(clock.CurrentSol(), 9);
}

TEST(SolClock, ManualAdvancesOnlyWhenTold) {
  SolClock clock = SolClock::Manual(3, 1000);
  EXPECT_TRUE(clock.manual());
  EXPECT_EQ(clock.CurrentSol(), 3);
  clock.Advance(2);
  EXPECT_EQ(clock.CurrentSol(), 5);
}

}  // namespace
}  // namespace vgm
