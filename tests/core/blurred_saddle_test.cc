#include "vgm/imaging/blurred_saddle.h"

#include <gtest/gtest.h>

#include <cmath>

namespace vgm {
namespace {

double Phi(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

// An independent reference: with n1 = (1, 0) and n2 = (rho, sqrt(1 - rho^2)), the blur is
// int phi(z) sgn(a + z) (2 Phi((b + rho z) / sqrt(1 - rho^2)) - 1) dz, by Simpson's rule on
// each side of the jump at z = -a.
double ReferenceBlur(double a, double b, double rho) {
  const double root = std::sqrt(1 - rho * rho);
  auto f = [&](double z) {
    return std::exp(-0.5 * z * z) / std::sqrt(2 * M_PI) * (2 * Phi((b + rho * z) / root) - 1);
  };
  auto simpson = [&](double lo, double hi) {
    const int n = 20000;
    const double h = (hi - lo) / n;
    double sum = f(lo) + f(hi);
    for (int i = 1; i < n; ++i) sum += (i % 2 ? 4 : 2) * f(lo + i * h);
    return sum * h / 3;
  };
  const double jump = std::clamp(-a, -12.0, 12.0);
  return simpson(jump, 12.0) - simpson(-12.0, jump);
}

TEST(BlurSaddle, IsTheProductOfTwoErfsForPerpendicularLines) {
  for (double a : {-2.5, -0.3, 0.0, 0.7, 3.0}) {
    for (double b : {-1.1, 0.2, 2.0}) {
      EXPECT_NEAR(BlurSaddle(a, b, 0).value,
                  std::erf(a / std::sqrt(2.0)) * std::erf(b / std::sqrt(2.0)), 1e-14);
    }
  }
}

TEST(BlurSaddle, MatchesADirectIntegrationAtEveryAngle) {
  // Down to 20 degrees between the lines (rho = cos 20 = 0.94), the detector's limit.
  for (double rho : {-0.94, -0.6, -0.2, 0.3, 0.5, 0.8, 0.94}) {
    for (double a : {-3.0, -1.0, -0.2, 0.0, 0.4, 1.5}) {
      for (double b : {-2.0, -0.5, 0.0, 0.3, 2.5}) {
        EXPECT_NEAR(BlurSaddle(a, b, rho).value, ReferenceBlur(a, b, rho), 2e-9)
            << "a " << a << " b " << b << " rho " << rho;
      }
    }
  }
}

TEST(BlurSaddle, DerivativesMatchFiniteDifferences) {
  const double h = 1e-6;
  for (double rho : {-0.8, -0.1, 0.45, 0.9}) {
    for (double a : {-1.7, -0.1, 0.6}) {
      for (double b : {-0.9, 0.05, 1.2}) {
        const BlurredSaddle s = BlurSaddle(a, b, rho);
        EXPECT_NEAR(s.d_a,
                    (BlurSaddle(a + h, b, rho).value - BlurSaddle(a - h, b, rho).value) / (2 * h),
                    1e-7);
        EXPECT_NEAR(s.d_b,
                    (BlurSaddle(a, b + h, rho).value - BlurSaddle(a, b - h, rho).value) / (2 * h),
                    1e-7);
        EXPECT_NEAR(s.d_rho,
                    (BlurSaddle(a, b, rho + h).value - BlurSaddle(a, b, rho - h).value) / (2 * h),
                    1e-6);
      }
    }
  }
}

TEST(BlurSaddle, KeepsThePatternsSymmetries) {
  for (double rho : {-0.7, 0.35}) {
    for (double a : {-1.2, 0.3}) {
      for (double b : {-0.4, 2.1}) {
        const double s = BlurSaddle(a, b, rho).value;
        EXPECT_NEAR(BlurSaddle(-a, -b, rho).value, s, 1e-13);   // point-symmetric about the centre
        EXPECT_NEAR(BlurSaddle(-a, b, -rho).value, -s, 1e-13);  // n1 -> -n1 flips the sign
        EXPECT_NEAR(BlurSaddle(b, a, rho).value, s, 1e-13);     // the lines' order does not matter
      }
    }
  }
  EXPECT_DEATH(BlurSaddle(0, 0, 1.0), "");
}

}  // namespace
}  // namespace vgm
