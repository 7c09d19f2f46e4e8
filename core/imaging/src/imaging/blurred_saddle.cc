#include "vgm/imaging/blurred_saddle.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "vgm/common/status.h"

namespace vgm {
namespace {

// Gauss-Legendre nodes and weights on [-1, 1], by Newton's method on P_n.
std::array<std::pair<double, double>, SaddleBlur::kNodes> GaussLegendre() {
  constexpr int n = SaddleBlur::kNodes;
  std::array<std::pair<double, double>, n> out{};
  for (int i = 0; i < n; ++i) {
    double x = std::cos(M_PI * (i + 0.75) / (n + 0.5)), dp = 0;
    for (int iteration = 0; iteration < 100; ++iteration) {
      double p0 = 1, p1 = x;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (x * p1 - p0) / (x * x - 1);
      const double step = p1 / dp;
      x -= step;
      if (std::abs(step) < 1e-15) break;
    }
    out[size_t(i)] = {x, 2 / ((1 - x * x) * dp * dp)};
  }
  return out;
}

}  // namespace

SaddleBlur::SaddleBlur(double rho) : rho_(rho) {
  VGM_CHECK(std::abs(rho) < 1);
  static const auto kGauss = GaussLegendre();
  const double top = std::asin(rho);
  for (int j = 0; j < kNodes; ++j) {
    const auto& [x, w] = kGauss[size_t(j)];
    const double t = 0.5 * top * (1 + x), cos_t = std::cos(t);
    sin_t_[size_t(j)] = std::sin(t);
    half_sec2_[size_t(j)] = 1 / (2 * cos_t * cos_t);
    weight_[size_t(j)] = 2 / M_PI * 0.5 * top * w;
  }
  root_ = std::sqrt(1 - rho * rho);
}

BlurredSaddle SaddleBlur::operator()(double a, double b) const {
  const double inv_sqrt2 = 1 / std::sqrt(2.0);
  BlurredSaddle out;
  out.value = std::erf(a * inv_sqrt2) * std::erf(b * inv_sqrt2);
  // Six sigmas from either line the pattern is that line's constant sign times the other's
  // blurred step, which the erf product already is (to 1e-9): the correction is only needed
  // where both lines are near.
  if (std::abs(a) < 6 && std::abs(b) < 6) {
    double integral = 0;
    for (int j = 0; j < kNodes; ++j) {
      integral += weight_[size_t(j)] * std::exp(-(a * a + b * b - 2 * a * b * sin_t_[size_t(j)]) *
                                                half_sec2_[size_t(j)]);
    }
    out.value += integral;
  }
  const double pdf_a = std::exp(-0.5 * a * a) / std::sqrt(2 * M_PI);
  const double pdf_b = std::exp(-0.5 * b * b) / std::sqrt(2 * M_PI);
  out.d_a = 2 * pdf_a * std::erf((b - rho_ * a) / root_ * inv_sqrt2);
  out.d_b = 2 * pdf_b * std::erf((a - rho_ * b) / root_ * inv_sqrt2);
  out.d_rho =
      4 * std::exp(-(a * a - 2 * rho_ * a * b + b * b) / (2 * root_ * root_)) / (2 * M_PI * root_);
  return out;
}

BlurredSaddle BlurSaddle(double a, double b, double rho) { return SaddleBlur(rho)(a, b); }

ShadedSaddleBlur::ShadedSaddleBlur(double rho_s1, double rho_s2) : s1_(rho_s1), s2_(rho_s2) {}

BlurredShadedSaddle ShadedSaddleBlur::operator()(double a1, double a2, double as,
                                                 const BlurredSaddle& print) const {
  const double inv_sqrt2 = 1 / std::sqrt(2.0);
  auto pdf = [](double a) { return std::exp(-0.5 * a * a) / std::sqrt(2 * M_PI); };
  BlurredShadedSaddle out;
  // One line's edge far: sgn(a_far + u) = sgn(a_far), so E[H sgn_near] is
  // (E[sgn_near] + E[sgn_s sgn_near]) / 2, the bivariate normal of the shade and the near line.
  auto one_line_far = [&](double a_far, double a_near, const SaddleBlur& shade_and_near,
                          double* d_near, double* d_rho) {
    const double sign = a_far > 0 ? 0.5 : -0.5;
    const BlurredSaddle b = shade_and_near(as, a_near);
    out.value = sign * (std::erf(a_near * inv_sqrt2) + b.value);
    *d_near = sign * (2 * pdf(a_near) + b.d_b);
    out.d_as = sign * b.d_a;
    *d_rho = sign * b.d_rho;
  };
  const double far = std::max({std::abs(a1), std::abs(a2), std::abs(as)});
  if (std::abs(as) == far) {  // H(a_s + u_s) is all but constant: Phi(a_s) times the print
    const double cdf = 0.5 * std::erfc(-as * inv_sqrt2);
    out.value = cdf * print.value;
    out.d_a1 = cdf * print.d_a;
    out.d_a2 = cdf * print.d_b;
    out.d_as = pdf(as) * print.value;
    out.d_rho12 = cdf * print.d_rho;
  } else if (std::abs(a1) == far) {
    one_line_far(a1, a2, s2_, &out.d_a2, &out.d_rho_s2);
  } else {
    one_line_far(a2, a1, s1_, &out.d_a1, &out.d_rho_s1);
  }
  return out;
}

AlongLineShade AlongLineShade::Of(const SaddleBlur& blur, const BlurredSaddle& print, double ak,
                                  double ao, double delta, int side) {
  const double pdf_o = std::exp(-0.5 * ao * ao) / std::sqrt(2 * M_PI);
  const BlurredSaddle shifted = blur(ak + delta, ao);
  AlongLineShade t;
  // Side +1: H(a_k + delta + u) sgn(a_k + u) is 2 [u > -a_k] - [u > -a_k - delta] for delta >= 0
  // and [u > -a_k - delta] otherwise; E[[u_k > -x] sgn(a_o + u_o)] = (E + S(x, a_o)) / 2.
  if (delta >= 0) {
    t.value = 0.5 * std::erf(ao / std::sqrt(2.0)) + print.value - 0.5 * shifted.value;
    t.d_ak = print.d_a - 0.5 * shifted.d_a;
    t.d_ao = pdf_o + print.d_b - 0.5 * shifted.d_b;
    t.d_rho = print.d_rho - 0.5 * shifted.d_rho;
    t.d_delta = -0.5 * shifted.d_a;
  } else {
    t.value = 0.5 * (std::erf(ao / std::sqrt(2.0)) + shifted.value);
    t.d_ak = 0.5 * shifted.d_a;
    t.d_ao = pdf_o + 0.5 * shifted.d_b;
    t.d_rho = 0.5 * shifted.d_rho;
    t.d_delta = 0.5 * shifted.d_a;
  }
  if (side < 0) {  // H(-x) = 1 - H(x): the print less the other side's
    t.value = print.value - t.value;
    t.d_ak = print.d_a - t.d_ak;
    t.d_ao = print.d_b - t.d_ao;
    t.d_rho = print.d_rho - t.d_rho;
    t.d_delta = -t.d_delta;
  }
  return t;
}

}  // namespace vgm
