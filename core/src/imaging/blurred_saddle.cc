#include "vgm/imaging/blurred_saddle.h"

#include <array>
#include <cmath>
#include <utility>

#include "vgm/common/status.h"

namespace vgm {

BlurredSaddle BlurSaddle(double a, double b, double rho) {
  VGM_CHECK(std::abs(rho) < 1);
  constexpr int kNodes = 12;
  static const auto kGauss = [] {  // nodes and weights on [-1, 1], by Newton on P_12
    std::array<std::pair<double, double>, kNodes> out{};
    for (int i = 0; i < kNodes; ++i) {
      double x = std::cos(M_PI * (i + 0.75) / (kNodes + 0.5)), dp = 0;
      for (int iteration = 0; iteration < 100; ++iteration) {
        double p0 = 1, p1 = x;
        for (int n = 2; n <= kNodes; ++n) {
          const double p2 = ((2 * n - 1) * x * p1 - (n - 1) * p0) / n;
          p0 = p1;
          p1 = p2;
        }
        dp = kNodes * (x * p1 - p0) / (x * x - 1);
        const double step = p1 / dp;
        x -= step;
        if (std::abs(step) < 1e-15) break;
      }
      out[size_t(i)] = {x, 2 / ((1 - x * x) * dp * dp)};
    }
    return out;
  }();
  const double inv_sqrt2 = 1 / std::sqrt(2.0);
  const double ea = std::erf(a * inv_sqrt2), eb = std::erf(b * inv_sqrt2);
  const double pdf_a = std::exp(-0.5 * a * a) / std::sqrt(2 * M_PI);
  const double pdf_b = std::exp(-0.5 * b * b) / std::sqrt(2 * M_PI);
  const double top = std::asin(rho), c2 = 1 - rho * rho, root = std::sqrt(c2);
  double integral = 0;
  for (const auto& [x, w] : kGauss) {
    const double t = 0.5 * top * (1 + x), cos_t = std::cos(t);
    integral += w * std::exp(-(a * a + b * b - 2 * a * b * std::sin(t)) / (2 * cos_t * cos_t));
  }
  BlurredSaddle out;
  out.value = ea * eb + 2 / M_PI * 0.5 * top * integral;
  out.d_a = 2 * pdf_a * std::erf((b - rho * a) / root * inv_sqrt2);
  out.d_b = 2 * pdf_b * std::erf((a - rho * b) / root * inv_sqrt2);
  out.d_rho = 4 * std::exp(-(a * a - 2 * rho * a * b + b * b) / (2 * c2)) / (2 * M_PI * root);
  return out;
}

}  // namespace vgm
