#include "vgm/imaging/blurred_saddle.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <tuple>
#include <vector>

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

// An independent reference for the shaded pattern: E[H(a_s + n_s . u) sgn(a1 + n1 . u)
// sgn(a2 + n2 . u)] for u ~ N(0, I) in the image plane, integrating over u_x by the midpoint rule
// and, at each u_x, exactly over u_y: the integrand is piecewise constant in u_y between the
// three edges' crossings.
double ReferenceShaded(double a1, double a2, double as, double phi1, double phi2, double phi_s) {
  const double n[3][2] = {{std::cos(phi1), std::sin(phi1)},
                          {std::cos(phi2), std::sin(phi2)},
                          {std::cos(phi_s), std::sin(phi_s)}};
  const double offset[3] = {a1, a2, as};
  const int steps = 40000;
  const double lo = -9, h = 18.0 / steps;
  double sum = 0;
  for (int i = 0; i < steps; ++i) {
    const double ux = lo + (i + 0.5) * h;
    std::vector<double> cuts = {-40, 40};
    for (int k = 0; k < 3; ++k) {
      if (std::abs(n[k][1]) > 1e-12) cuts.push_back(-(offset[k] + n[k][0] * ux) / n[k][1]);
    }
    std::sort(cuts.begin(), cuts.end());
    double inner = 0;
    for (size_t j = 0; j + 1 < cuts.size(); ++j) {
      const double uy = 0.5 * (cuts[j] + cuts[j + 1]);
      double g[3];
      for (int k = 0; k < 3; ++k) g[k] = offset[k] + n[k][0] * ux + n[k][1] * uy;
      const double value = (g[2] > 0) * (g[0] > 0 ? 1 : -1) * (g[1] > 0 ? 1 : -1);
      inner += value * (Phi(cuts[j + 1]) - Phi(cuts[j]));
    }
    sum += inner * std::exp(-0.5 * ux * ux) / std::sqrt(2 * M_PI) * h;
  }
  return sum;
}

BlurredShadedSaddle Shaded(double a1, double a2, double as, double phi1, double phi2,
                           double phi_s) {
  const BlurredSaddle print = BlurSaddle(a1, a2, std::cos(phi1 - phi2));
  return ShadedSaddleBlur(std::cos(phi_s - phi1), std::cos(phi_s - phi2))(a1, a2, as, print);
}

TEST(ShadedSaddleBlur, MatchesADirectIntegrationWhereAnEdgeIsFar) {
  // Shade edges across, along (5 degrees off) and at a slant to the lines, near and far.
  const double phi1 = 0.3, phi2 = 1.6;
  int checked = 0;
  double worst = 0;
  for (double phi_s : {0.35, 1.0, 1.55, 2.6}) {
    for (double a1 : {-4.0, -0.7, 0.2, 3.5}) {
      for (double a2 : {-3.2, -0.3, 1.1, 5.0}) {
        for (double as : {-3.6, -1.0, 0.4, 4.2}) {
          if (std::max({std::abs(a1), std::abs(a2), std::abs(as)}) < 3) continue;
          const double got = Shaded(a1, a2, as, phi1, phi2, phi_s).value;
          const double want = ReferenceShaded(a1, a2, as, phi1, phi2, phi_s);
          worst = std::max(worst, std::abs(got - want));
          EXPECT_NEAR(got, want, 2 * Phi(-3))  // the documented bound
              << a1 << " " << a2 << " " << as << " " << phi_s;
          ++checked;
        }
      }
    }
  }
  EXPECT_GT(checked, 150);
  EXPECT_GT(worst, 0);  // the comparison is not vacuous
}

TEST(ShadedSaddleBlur, IsThePrintInFullLightAndNothingInFullShade) {
  for (double a1 : {-0.5, 0.8}) {
    for (double a2 : {-1.3, 0.2}) {
      const double print = BlurSaddle(a1, a2, std::cos(0.3 - 1.6)).value;
      EXPECT_NEAR(Shaded(a1, a2, 8.0, 0.3, 1.6, 2.4).value, print, 1e-12);
      EXPECT_NEAR(Shaded(a1, a2, -8.0, 0.3, 1.6, 2.4).value, 0.0, 1e-12);
    }
  }
}

TEST(ShadedSaddleBlur, DerivativesMatchFiniteDifferences) {
  const double h = 1e-6;
  const double phi1 = 0.3, phi2 = 1.6;
  for (double phi_s : {0.9, 2.4}) {  // |rho| <= 0.9, where the quadrature's own derivative holds
    // One point in each of the three closed forms (the far edge: line 1, line 2, the shade's).
    for (auto [a1, a2, as] :
         {std::tuple{4.0, 0.5, -0.8}, std::tuple{-0.6, -3.8, 1.1}, std::tuple{0.9, -1.2, 3.9}}) {
      const double rho12 = std::cos(phi1 - phi2);
      const double rho_s1 = std::cos(phi_s - phi1), rho_s2 = std::cos(phi_s - phi2);
      auto value = [&](double b1, double b2, double bs, double r12, double rs1, double rs2) {
        return ShadedSaddleBlur(rs1, rs2)(b1, b2, bs, BlurSaddle(b1, b2, r12)).value;
      };
      const BlurredShadedSaddle t =
          ShadedSaddleBlur(rho_s1, rho_s2)(a1, a2, as, BlurSaddle(a1, a2, rho12));
      const double v = 1 / (2 * h);
      EXPECT_NEAR(t.d_a1,
                  (value(a1 + h, a2, as, rho12, rho_s1, rho_s2) -
                   value(a1 - h, a2, as, rho12, rho_s1, rho_s2)) *
                      v,
                  1e-7);
      EXPECT_NEAR(t.d_a2,
                  (value(a1, a2 + h, as, rho12, rho_s1, rho_s2) -
                   value(a1, a2 - h, as, rho12, rho_s1, rho_s2)) *
                      v,
                  1e-7);
      EXPECT_NEAR(t.d_as,
                  (value(a1, a2, as + h, rho12, rho_s1, rho_s2) -
                   value(a1, a2, as - h, rho12, rho_s1, rho_s2)) *
                      v,
                  1e-7);
      EXPECT_NEAR(t.d_rho12,
                  (value(a1, a2, as, rho12 + h, rho_s1, rho_s2) -
                   value(a1, a2, as, rho12 - h, rho_s1, rho_s2)) *
                      v,
                  1e-7);
      EXPECT_NEAR(t.d_rho_s1,
                  (value(a1, a2, as, rho12, rho_s1 + h, rho_s2) -
                   value(a1, a2, as, rho12, rho_s1 - h, rho_s2)) *
                      v,
                  1e-7);
      EXPECT_NEAR(t.d_rho_s2,
                  (value(a1, a2, as, rho12, rho_s1, rho_s2 + h) -
                   value(a1, a2, as, rho12, rho_s1, rho_s2 - h)) *
                      v,
                  1e-7);
    }
  }
}

// Where all three edges are near: lines crossing at 75 and 30 degrees, the shade's edge across
// them, 5 degrees off one and at a slant, the blur's centre inside the lit square and outside.
TEST(ExactShadedSaddleBlur, MatchesADirectIntegrationWhereAllThreeEdgesAreNear) {
  int checked = 0;
  for (auto [phi1, phi2] : {std::pair{0.3, 1.6}, std::pair{-0.2, 0.32}}) {
    for (double phi_s : {phi1 + 0.09, 1.0, 2.6, -2.0}) {
      const ExactShadedSaddleBlur exact(phi1, phi2, phi_s);
      for (double a1 : {-2.4, -0.3, 0.0, 1.7}) {
        for (double a2 : {-1.1, 0.2, 2.9}) {
          for (double as : {-2.2, -0.1, 0.6, 2.5}) {
            EXPECT_NEAR(exact(a1, a2, as).value, ReferenceShaded(a1, a2, as, phi1, phi2, phi_s),
                        1e-7)
                << a1 << " " << a2 << " " << as << " " << phi1 << " " << phi2 << " " << phi_s;
            ++checked;
          }
        }
      }
    }
  }
  EXPECT_EQ(checked, 384);
}

// Where an edge is far the closed forms hold to their documented bound, and in full light and
// full shade the exact form is the print and nothing.
TEST(ExactShadedSaddleBlur, AgreesWithTheClosedFormsWhereAnEdgeIsFar) {
  const double phi1 = 0.3, phi2 = 1.6;
  double worst = 0;
  // Not within 20 degrees of a line: there the closed forms' own quadrature (Drezner and
  // Wesolowsky's at |rho| > 0.99) is off by 1e-7, while the exact form still matches the direct
  // integration (the test above, 5 degrees off).
  for (double phi_s : {0.8, 1.0, 2.6}) {
    const ExactShadedSaddleBlur exact(phi1, phi2, phi_s);
    for (double far : {-4.5, 4.0, 6.0}) {
      for (double b : {-1.3, 0.4}) {
        for (double c : {-0.8, 1.9}) {
          for (auto [a1, a2, as] :
               {std::tuple{far, b, c}, std::tuple{b, far, c}, std::tuple{b, c, far}}) {
            const double got = exact(a1, a2, as).value;
            const double want = Shaded(a1, a2, as, phi1, phi2, phi_s).value;
            EXPECT_NEAR(got, want, 2 * Phi(-std::abs(far))) << a1 << " " << a2 << " " << as;
            worst = std::max(worst, std::abs(got - want));
          }
        }
      }
    }
    for (double a1 : {-0.5, 0.8}) {
      EXPECT_NEAR(exact(a1, 0.2, 12.0).value, BlurSaddle(a1, 0.2, std::cos(phi1 - phi2)).value,
                  1e-12);
      EXPECT_NEAR(exact(a1, 0.2, -12.0).value, 0.0, 1e-12);
    }
  }
  EXPECT_GT(worst, 1e-12);  // the closed forms are an approximation there, and it shows
}

TEST(ExactShadedSaddleBlur, DerivativesMatchFiniteDifferences) {
  const double h = 1e-6, v = 1 / (2 * h);
  for (auto [phi1, phi2, phi_s] :
       {std::tuple{0.3, 1.6, 1.0}, std::tuple{-0.2, 0.32, 0.41}, std::tuple{0.3, 1.6, -2.0}}) {
    for (auto [a1, a2, as] : {std::tuple{0.4, -0.7, 0.3}, std::tuple{-1.1, 0.9, -0.6},
                              std::tuple{2.2, 1.4, -1.9}, std::tuple{-0.2, -2.5, 1.2}}) {
      auto value = [&](double b1, double b2, double bs, double p1, double p2, double ps) {
        return ExactShadedSaddleBlur(p1, p2, ps)(b1, b2, bs).value;
      };
      const ExactShadedSaddle t = ExactShadedSaddleBlur(phi1, phi2, phi_s)(a1, a2, as);
      EXPECT_NE(t.d_a1, 0.0);
      EXPECT_NEAR(
          t.d_a1,
          (value(a1 + h, a2, as, phi1, phi2, phi_s) - value(a1 - h, a2, as, phi1, phi2, phi_s)) * v,
          1e-7);
      EXPECT_NEAR(
          t.d_a2,
          (value(a1, a2 + h, as, phi1, phi2, phi_s) - value(a1, a2 - h, as, phi1, phi2, phi_s)) * v,
          1e-7);
      EXPECT_NEAR(
          t.d_as,
          (value(a1, a2, as + h, phi1, phi2, phi_s) - value(a1, a2, as - h, phi1, phi2, phi_s)) * v,
          1e-7);
      EXPECT_NEAR(
          t.d_phi1,
          (value(a1, a2, as, phi1 + h, phi2, phi_s) - value(a1, a2, as, phi1 - h, phi2, phi_s)) * v,
          1e-7);
      EXPECT_NEAR(
          t.d_phi2,
          (value(a1, a2, as, phi1, phi2 + h, phi_s) - value(a1, a2, as, phi1, phi2 - h, phi_s)) * v,
          1e-7);
      EXPECT_NEAR(
          t.d_phi_s,
          (value(a1, a2, as, phi1, phi2, phi_s + h) - value(a1, a2, as, phi1, phi2, phi_s - h)) * v,
          1e-7);
      // Turning every normal together at fixed distances changes nothing: the blur is isotropic.
      EXPECT_NEAR(t.d_phi1 + t.d_phi2 + t.d_phi_s, 0.0, 1e-12);
    }
  }
}

// A shade whose edge runs parallel to a line, at any offset from it and on either side, against
// the same independent integration (its edge the line's own direction, or the opposite one).
TEST(AlongLineShade, MatchesADirectIntegrationAtEveryOffset) {
  const double phi[2] = {0.3, 1.6};
  const SaddleBlur blur(std::cos(phi[0] - phi[1]));
  int checked = 0;
  for (int k = 0; k < 2; ++k) {
    for (int side : {1, -1}) {
      for (double delta : {-2.5, -0.4, 0.0, 0.3, 1.8}) {
        for (double ak : {-1.7, -0.2, 0.6, 3.1}) {
          for (double ao : {-2.2, 0.1, 0.9}) {
            const double a1 = k == 0 ? ak : ao, a2 = k == 0 ? ao : ak;
            const double phi_s = side > 0 ? phi[k] : phi[k] + M_PI;
            const double want = ReferenceShaded(a1, a2, side * (ak + delta), phi[0], phi[1], phi_s);
            EXPECT_NEAR(AlongLineShade::Of(blur, blur(ak, ao), ak, ao, delta, side).value, want,
                        1e-6)
                << k << " " << side << " " << delta << " " << ak << " " << ao;
            ++checked;
          }
        }
      }
    }
  }
  EXPECT_EQ(checked, 240);
  // On the line itself the shade halves the print's blur (the two sides' shares are equal).
  const double s = blur(0.4, -0.3).value;
  EXPECT_NEAR(AlongLineShade::Of(blur, blur(0.4, -0.3), 0.4, -0.3, 0.0, 1).value +
                  AlongLineShade::Of(blur, blur(0.4, -0.3), 0.4, -0.3, 0.0, -1).value,
              s, 1e-12);
}

TEST(AlongLineShade, DerivativesMatchFiniteDifferences) {
  const double h = 1e-6, rho = std::cos(0.3 - 1.6);
  for (int side : {1, -1}) {
    for (auto [ak, ao, delta] : {std::tuple{0.4, -0.7, 0.9}, std::tuple{-1.1, 0.3, -0.6}}) {
      auto value = [&](double bk, double bo, double r, double d) {
        return AlongLineShade::Of(SaddleBlur(r), SaddleBlur(r)(bk, bo), bk, bo, d, side).value;
      };
      const AlongLineShade t =
          AlongLineShade::Of(SaddleBlur(rho), SaddleBlur(rho)(ak, ao), ak, ao, delta, side);
      const double v = 1 / (2 * h);
      EXPECT_NEAR(t.d_ak, (value(ak + h, ao, rho, delta) - value(ak - h, ao, rho, delta)) * v,
                  1e-7);
      EXPECT_NEAR(t.d_ao, (value(ak, ao + h, rho, delta) - value(ak, ao - h, rho, delta)) * v,
                  1e-7);
      EXPECT_NEAR(t.d_rho, (value(ak, ao, rho + h, delta) - value(ak, ao, rho - h, delta)) * v,
                  1e-7);
      EXPECT_NEAR(t.d_delta, (value(ak, ao, rho, delta + h) - value(ak, ao, rho, delta - h)) * v,
                  1e-7);
    }
  }
}

}  // namespace
}  // namespace vgm
