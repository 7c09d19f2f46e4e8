// The blur of a checker's sign pattern, the model the detector fits at a saddle.
#pragma once

#include <array>

namespace vgm {

// sgn(d1) sgn(d2) blurred by an isotropic Gaussian of sigma s, at a = d1 / s, b = d2 / s, for
// boundary lines whose unit normals have n1 . n2 = rho (|rho| < 1): E[sgn(a + u1) sgn(b + u2)]
// with u1, u2 standard normal and corr(u1, u2) = rho, which is 4 Phi2(a, b; rho) - 2 Phi(a) -
// 2 Phi(b) + 1. For rho = 0 it is the product of two erfs; otherwise it differs from that by
// Drezner and Wesolowsky's integral (2 / pi) int_0^asin(rho) exp(-(a^2 + b^2 - 2 a b sin t) /
// (2 cos^2 t)) dt, taken by 12-point Gauss-Legendre. Exact for lines at any angle, so that a
// window which is not point-symmetric about the centre (pixels left out near a shadow's edge,
// clipped pixels) does not pull the fitted centre.
struct BlurredSaddle {
  double value = 0;
  double d_a = 0, d_b = 0, d_rho = 0;  // its partial derivatives
};

// The same for many (a, b) at one rho, with what depends on rho alone computed once.
class SaddleBlur {
 public:
  static constexpr int kNodes = 12;
  explicit SaddleBlur(double rho);
  BlurredSaddle operator()(double a, double b) const;

 private:
  double rho_, root_;
  std::array<double, kNodes> sin_t_, half_sec2_, weight_;
};

BlurredSaddle BlurSaddle(double a, double b, double rho);

// The same pattern in part shaded: E[H(a_s + u_s) sgn(a1 + u1) sgn(a2 + u2)], H the unit step,
// for a shade beyond a straight edge at a_s = d_s / s whose unit normal makes n_s . n_k =
// rho_sk with the boundary lines' (u_s, u1, u2 the blur projected on the three normals). The
// blurred product of a shade and the print, which is not the product of their blurs wherever the
// shade's edge comes near a line. Where one of the three edges is far (> 3 sigmas, the error
// below 2 Phi(-3) of the pattern's range) it is exact in closed form from the two near edges'
// joint blur: sgn(a_k) E[H(a_s + u_s) sgn(a_j + u_j)] when line k is the far one, Phi(a_s) times
// the print when the shade's edge is. Where all three are near, no closed form holds:
// ExactShadedSaddleBlur below.
struct BlurredShadedSaddle {
  double value = 0;
  double d_a1 = 0, d_a2 = 0, d_as = 0;             // partial derivatives by the distances
  double d_rho12 = 0, d_rho_s1 = 0, d_rho_s2 = 0;  // and by the correlations
};

class ShadedSaddleBlur {
 public:
  ShadedSaddleBlur(double rho_s1, double rho_s2);
  // `print` is SaddleBlur(rho12)(a1, a2), which a caller has at hand.
  BlurredShadedSaddle operator()(double a1, double a2, double as, const BlurredSaddle& print) const;

 private:
  SaddleBlur s1_, s2_;
};

// The same shaded pattern where all three edges are near, where the form above does not hold:
// exact at any distances and angles. With u_k = n_k . u and P(K) the blur's measure of
// {u_k > -a_k for k in K}, H sgn sgn = H (4 H1 H2 - 2 H1 - 2 H2 + 1) gives
// 4 P(s, 1, 2) - 2 P(s, 1) - 2 P(s, 2) + Phi(a_s). Each P is the Gaussian measure of a convex
// polygon (the half-planes clipped to 10 sigmas), summed over the triangles its edges make with
// the blur's centre, each a difference of Owen's T functions; its derivative by a_k is the
// density along edge k, and by n_k's angle (a_k held) that density's first moment along it,
// both in closed form from the edge's ends. Its angles are the normals' directions,
// n_k = (cos phi_k, sin phi_k), so that no sign of orientation is lost in a correlation.
struct ExactShadedSaddle {
  double value = 0;
  double d_a1 = 0, d_a2 = 0, d_as = 0;         // partial derivatives by the distances
  double d_phi1 = 0, d_phi2 = 0, d_phi_s = 0;  // and by the normals' angles, distances held
};

class ExactShadedSaddleBlur {
 public:
  ExactShadedSaddleBlur(double phi1, double phi2, double phi_s);
  ExactShadedSaddle operator()(double a1, double a2, double as) const;

 private:
  std::array<std::array<double, 2>, 3> n_;  // lines 1, 2, the shade's edge
};

// The same pattern shaded beyond an edge parallel to boundary line k, at delta (in blur sigmas)
// from it: E[H(side (a_k + delta + u_k)) sgn(a_k + u_k) sgn(a_o + u_o)], side = +1 or -1 the
// shaded side, line o the other. The general form above degenerates here (the shade's and line
// k's blurs are one, |rho_sk| = 1); this one is exact at every offset, from the print's own blur
// S at (a_k, a_o) and (a_k + delta, a_o): for side +1, with E = erf(a_o / sqrt 2),
//   delta >= 0: E / 2 + S(a_k, a_o) - S(a_k + delta, a_o) / 2,
//   delta <  0: (E + S(a_k + delta, a_o)) / 2,
// and for side -1 the print less that. A shade along a line is what the other form cannot
// separate from the line's own step.
struct AlongLineShade {
  double value = 0;
  double d_ak = 0, d_ao = 0, d_rho = 0, d_delta = 0;  // its partial derivatives
  // `blur` is SaddleBlur(n_k . n_o) and `print` its value at (a_k, a_o), which a caller has at
  // hand.
  static AlongLineShade Of(const SaddleBlur& blur, const BlurredSaddle& print, double ak, double ao,
                           double delta, int side);
};

}  // namespace vgm
