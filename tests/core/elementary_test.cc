#include "vgm/camera/internal/elementary.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace vgm::internal {
namespace {

// |a - b| in units of b's last place.
double Ulps(double a, double b) {
  const double spacing = std::nextafter(std::abs(b), INFINITY) - std::abs(b);
  return std::abs(a - b) / spacing;
}

TEST(AtanUpper, WithinTwoUlpOfLibmOverEveryScaleAndQuadrant) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(0, 1), signed_unit(-1, 1);
  double worst = 0;
  for (int i = 0; i < 2000000; ++i) {
    const double y = std::ldexp(unit(rng), -static_cast<int>(rng() % 60));
    const double x = std::ldexp(signed_unit(rng), -static_cast<int>(rng() % 60));
    worst = std::max(worst, Ulps(AtanUpper(y, x), std::atan2(y, x)));
  }
  EXPECT_LE(worst, 2.0);
  EXPECT_EQ(AtanUpper(0.0, 1.0), 0.0);
  EXPECT_EQ(AtanUpper(0.0, -1.0), std::atan2(0.0, -1.0));
  EXPECT_EQ(AtanUpper(1.0, 0.0), std::atan2(1.0, 0.0));
  EXPECT_EQ(AtanUpper(1.0, 1.0), std::atan2(1.0, 1.0));
}

TEST(TanFirstQuadrant, WithinEightUlpAwayFromThePoleAndRelativeTwoE15Near) {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> quadrant(0, M_PI / 2);
  double worst = 0, worst_near_pole = 0;
  for (int i = 0; i < 2000000; ++i) {
    const double x = i % 3 == 0 ? std::ldexp(1.0, -static_cast<int>(rng() % 60)) : quadrant(rng);
    if (x < 1.5) worst = std::max(worst, Ulps(TanFirstQuadrant(x), std::tan(x)));
    const double near = M_PI / 2 - std::ldexp(1.0, -static_cast<int>(rng() % 50) - 3);
    worst_near_pole =
        std::max(worst_near_pole, std::abs(TanFirstQuadrant(near) / std::tan(near) - 1.0));
  }
  EXPECT_LE(worst, 8.0);
  // Within 2e-15 relative where tan itself amplifies its argument's rounding a millionfold.
  EXPECT_LE(worst_near_pole, 2e-15);
  EXPECT_EQ(TanFirstQuadrant(0.0), 0.0);
}

}  // namespace
}  // namespace vgm::internal
