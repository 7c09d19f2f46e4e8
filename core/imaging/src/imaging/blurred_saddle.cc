#include "vgm/imaging/blurred_saddle.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>
#include <utility>

#include "vgm/common/status.h"

namespace vgm {
namespace {

// Gauss-Legendre nodes and weights on [-1, 1], by Newton's method on P_n.
template <int n>
std::array<std::pair<double, double>, n> GaussLegendre() {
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

double Pdf(double x) { return std::exp(-0.5 * x * x) / std::sqrt(2 * M_PI); }
double Cdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

// Owen's T(h, a) = (1 / 2 pi) int_0^a exp(-h^2 (1 + x^2) / 2) / (1 + x^2) dx for 0 <= a <= 1,
// by 16-point Gauss-Legendre: the integrand is analytic with its nearest poles at +-i, where
// the rule converges fast (the exact form it serves matches a direct integration to 1e-7 in
// tests/core/blurred_saddle_test.cc, the bound of that integration).
double OwenTUpToOne(double h, double a) {
  static const auto kGauss = GaussLegendre<16>();
  double sum = 0;
  for (const auto& [x, w] : kGauss) {
    const double t = 0.5 * a * (1 + x), q = 1 + t * t;
    sum += w * std::exp(-0.5 * h * h * q) / q;
  }
  return 0.5 * a * sum / (2 * M_PI);
}

// T(h, a) for h, a >= 0; above a = 1 by T(h, a) + T(a h, 1 / a) = (Phi(h) + Phi(a h)) / 2 -
// Phi(h) Phi(a h).
double OwenT(double h, double a) {
  if (a <= 1) return OwenTUpToOne(h, a);
  const double ph = Cdf(h), pah = Cdf(a * h);
  return 0.5 * (ph + pah) - ph * pah - OwenTUpToOne(a * h, 1 / a);
}

// The blur's measure of the triangle between its centre, the foot of the perpendicular on a line
// h > 0 away, and the point t along that line: P(0 < X < h, 0 < Y < X t / h), odd in t.
double FootTriangle(double h, double t) {
  const double a = std::abs(t) / h;
  // Beyond 9 sigmas the Gaussian's tail (T(9, a) < 1e-19) is nothing: the sector's share.
  const double v = std::atan(a) / (2 * M_PI) - (h > 9 ? 0.0 : OwenT(h, a));
  return t < 0 ? -v : v;
}

using Vec2 = std::array<double, 2>;

// The standard bivariate normal's measure of {u : n_k . u + a_k >= 0 for each k in `planes`}
// (indices into n and a), with its derivatives by each a_k and by each n_k's angle, a_k held.
struct PlanesMeasure {
  double value = 0;
  std::array<double, 3> d_a{}, d_phi{};
};

PlanesMeasure MeasureOfHalfPlanes(const std::array<Vec2, 3>& n, const std::array<double, 3>& a,
                                  std::initializer_list<int> planes) {
  // The polygon: a square of 10 sigmas' half-width, counter-clockwise, clipped by each plane.
  constexpr double kReach = 10;
  constexpr int kMaxVertices = 8;
  std::array<Vec2, kMaxVertices> vertex{
      {{-kReach, -kReach}, {kReach, -kReach}, {kReach, kReach}, {-kReach, kReach}}};
  int count = 4;
  for (const int k : planes) {
    std::array<Vec2, kMaxVertices> kept{};
    int kept_count = 0;
    auto g = [&](const Vec2& p) {
      return n[size_t(k)][0] * p[0] + n[size_t(k)][1] * p[1] + a[size_t(k)];
    };
    for (int i = 0; i < count; ++i) {
      const Vec2& p = vertex[size_t(i)];
      const Vec2& q = vertex[size_t((i + 1) % count)];
      const double gp = g(p), gq = g(q);
      if (gp >= 0) kept[size_t(kept_count++)] = p;
      if ((gp >= 0) != (gq >= 0)) {
        const double s = gp / (gp - gq);
        kept[size_t(kept_count++)] = {p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1])};
      }
    }
    vertex = kept;
    count = kept_count;
    if (count < 3) break;
  }
  PlanesMeasure out;
  if (count >= 3) {
    // Each edge AB and the centre O make a triangle, signed by its orientation; each triangle is
    // the difference of two right triangles on the foot of the perpendicular from O.
    for (int i = 0; i < count; ++i) {
      const Vec2& p = vertex[size_t(i)];
      const Vec2& q = vertex[size_t((i + 1) % count)];
      const double dx = q[0] - p[0], dy = q[1] - p[1], length = std::hypot(dx, dy);
      if (length < 1e-15) continue;
      const double ex = dx / length, ey = dy / length;
      const double h = p[0] * ey - p[1] * ex;  // > 0 where O is on the inner side
      if (std::abs(h) < 1e-300) continue;      // a line through O: no area
      const double tp = p[0] * ex + p[1] * ey, tq = q[0] * ex + q[1] * ey;
      const double v = FootTriangle(std::abs(h), tq) - FootTriangle(std::abs(h), tp);
      out.value += h > 0 ? v : -v;
    }
  }
  // Moving line k out by da_k adds the density along its edge; turning n_k by dphi moves the
  // point t along the line by t dphi. On line k, u = -a_k n_k + t e_k, e_k = (-n_k.y, n_k.x),
  // and each other plane j bounds t by a_j - a_k n_j . n_k + t n_j . e_k >= 0.
  for (const int k : planes) {
    const Vec2& nk = n[size_t(k)];
    double lo = -1e300, hi = 1e300;
    for (const int j : planes) {
      if (j == k) continue;
      const Vec2& nj = n[size_t(j)];
      const double c = -nj[0] * nk[1] + nj[1] * nk[0];
      const double b = a[size_t(j)] - a[size_t(k)] * (nj[0] * nk[0] + nj[1] * nk[1]);
      if (std::abs(c) < 1e-12) {
        if (b < 0) hi = lo;  // parallel and beyond: no edge
      } else if (c > 0) {
        lo = std::max(lo, -b / c);
      } else {
        hi = std::min(hi, -b / c);
      }
    }
    if (lo >= hi) continue;
    const double density = Pdf(a[size_t(k)]);
    out.d_a[size_t(k)] = density * (Cdf(hi) - Cdf(lo));
    out.d_phi[size_t(k)] = density * (Pdf(lo) - Pdf(hi));
  }
  return out;
}

}  // namespace

SaddleBlur::SaddleBlur(double rho) : rho_(rho) {
  VGM_CHECK(std::abs(rho) < 1);
  static const auto kGauss = GaussLegendre<kNodes>();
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
  out.d_a = 2 * Pdf(a) * std::erf((b - rho_ * a) / root_ * inv_sqrt2);
  out.d_b = 2 * Pdf(b) * std::erf((a - rho_ * b) / root_ * inv_sqrt2);
  out.d_rho =
      4 * std::exp(-(a * a - 2 * rho_ * a * b + b * b) / (2 * root_ * root_)) / (2 * M_PI * root_);
  return out;
}

BlurredSaddle BlurSaddle(double a, double b, double rho) { return SaddleBlur(rho)(a, b); }

ShadedSaddleBlur::ShadedSaddleBlur(double rho_s1, double rho_s2) : s1_(rho_s1), s2_(rho_s2) {}

BlurredShadedSaddle ShadedSaddleBlur::operator()(double a1, double a2, double as,
                                                 const BlurredSaddle& print) const {
  const double inv_sqrt2 = 1 / std::sqrt(2.0);
  BlurredShadedSaddle out;
  // One line's edge far: sgn(a_far + u) = sgn(a_far), so E[H sgn_near] is
  // (E[sgn_near] + E[sgn_s sgn_near]) / 2, the bivariate normal of the shade and the near line.
  auto one_line_far = [&](double a_far, double a_near, const SaddleBlur& shade_and_near,
                          double* d_near, double* d_rho) {
    const double sign = a_far > 0 ? 0.5 : -0.5;
    const BlurredSaddle b = shade_and_near(as, a_near);
    out.value = sign * (std::erf(a_near * inv_sqrt2) + b.value);
    *d_near = sign * (2 * Pdf(a_near) + b.d_b);
    out.d_as = sign * b.d_a;
    *d_rho = sign * b.d_rho;
  };
  const double far = std::max({std::abs(a1), std::abs(a2), std::abs(as)});
  if (std::abs(as) == far) {  // H(a_s + u_s) is all but constant: Phi(a_s) times the print
    const double cdf = 0.5 * std::erfc(-as * inv_sqrt2);
    out.value = cdf * print.value;
    out.d_a1 = cdf * print.d_a;
    out.d_a2 = cdf * print.d_b;
    out.d_as = Pdf(as) * print.value;
    out.d_rho12 = cdf * print.d_rho;
  } else if (std::abs(a1) == far) {
    one_line_far(a1, a2, s2_, &out.d_a2, &out.d_rho_s2);
  } else {
    one_line_far(a2, a1, s1_, &out.d_a1, &out.d_rho_s1);
  }
  return out;
}

ExactShadedSaddleBlur::ExactShadedSaddleBlur(double phi1, double phi2, double phi_s)
    : n_{{{std::cos(phi1), std::sin(phi1)},
          {std::cos(phi2), std::sin(phi2)},
          {std::cos(phi_s), std::sin(phi_s)}}} {}

ExactShadedSaddle ExactShadedSaddleBlur::operator()(double a1, double a2, double as) const {
  const std::array<double, 3> a{a1, a2, as};
  const PlanesMeasure all = MeasureOfHalfPlanes(n_, a, {0, 1, 2});
  const PlanesMeasure with1 = MeasureOfHalfPlanes(n_, a, {0, 2});
  const PlanesMeasure with2 = MeasureOfHalfPlanes(n_, a, {1, 2});
  // 4 P(s, 1, 2) - 2 P(s, 1) - 2 P(s, 2) + Phi(a_s).
  auto combine = [&](const std::array<double, 3>& d_all, const std::array<double, 3>& d1,
                     const std::array<double, 3>& d2,
                     size_t k) { return 4 * d_all[k] - 2 * d1[k] - 2 * d2[k]; };
  ExactShadedSaddle out;
  out.value = 4 * all.value - 2 * with1.value - 2 * with2.value + Cdf(as);
  out.d_a1 = combine(all.d_a, with1.d_a, with2.d_a, 0);
  out.d_a2 = combine(all.d_a, with1.d_a, with2.d_a, 1);
  out.d_as = combine(all.d_a, with1.d_a, with2.d_a, 2) + Pdf(as);
  out.d_phi1 = combine(all.d_phi, with1.d_phi, with2.d_phi, 0);
  out.d_phi2 = combine(all.d_phi, with1.d_phi, with2.d_phi, 1);
  out.d_phi_s = combine(all.d_phi, with1.d_phi, with2.d_phi, 2);
  return out;
}

AlongLineShade AlongLineShade::Of(const SaddleBlur& blur, const BlurredSaddle& print, double ak,
                                  double ao, double delta, int side) {
  const double pdf_o = Pdf(ao);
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
