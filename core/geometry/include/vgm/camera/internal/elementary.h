// The two elementary functions that dominate CAHVORE projection, for doubles: atan2 on the
// upper half plane and tan on [0, pi/2). glibc's are correctly rounded and cost 12-16 ns each;
// these are Cody-Waite range reductions with rational minimax approximations (the classic
// Cephes forms) within 2 ulp of them (atan) and 8 ulp (tan below 1.5 rad; 2e-15 relative nearer the
// pole) (tests/core/elementary_test.cc sweeps them against libm), at a fraction of the cost. Other
// scalars (ceres::Jet) use the std functions.
#pragma once

#include <cmath>

namespace vgm::internal {

// atan2(y, x) for y >= 0: in [0, pi]. (0, 0) gives 0, (0, x < 0) gives pi.
inline double AtanUpper(double y, double x) {
  constexpr double kPiOver2 = 1.57079632679489661923;
  constexpr double kPiOver4 = 0.785398163397448309616;
  constexpr double kPi = 3.14159265358979323846;
  constexpr double kMoreBits = 6.123233995736765886130e-17;  // pi/2 - kPiOver2
  constexpr double kTan3PiOver8 = 2.41421356237309504880;
  if (y == 0.0) return x < 0.0 ? kPi : 0.0;
  const double ax = std::abs(x);
  // t = y / |x| >= 0, reduced to |t| <= tan(pi/8) by atan t = pi/2 + atan(-1/t) or
  // pi/4 + atan((t - 1) / (t + 1)).
  double t, base, extra;
  if (y > kTan3PiOver8 * ax) {
    t = -ax / y;
    base = kPiOver2;
    extra = kMoreBits;
  } else if (y > 0.66 * ax) {
    t = (y - ax) / (y + ax);
    base = kPiOver4;
    extra = 0.5 * kMoreBits;
  } else {
    t = y / ax;
    base = 0.0;
    extra = 0.0;
  }
  const double z = t * t;
  const double p = (((-8.750608600031904122785e-1 * z - 1.615753718733365076637e1) * z -
                     7.500855792314704667340e1) *
                        z -
                    1.228866684490136173410e2) *
                       z -
                   6.485021904942025371773e1;
  const double q = ((((z + 2.485846490142306297962e1) * z + 1.650270098316988542046e2) * z +
                     4.328810604912902668951e2) *
                        z +
                    4.853903996359136964868e2) *
                       z +
                   1.945506571482613964425e2;
  const double atan_t = base + (t * z * p / q + extra + t);
  return x < 0.0 ? (kPi - atan_t) : atan_t;
}

// tan(x) for x in [0, pi/2).
inline double TanFirstQuadrant(double x) {
  // Three-part pi/4 so that x - pi/2 keeps its digits near the pole.
  constexpr double kDp1 = 7.853981554508209228515625e-1;
  constexpr double kDp2 = 7.94662735614792836714e-9;
  constexpr double kDp3 = 3.06161699786838294307e-17;
  constexpr double kFourOverPi = 1.27323954473516268615;
  const bool upper = x * kFourOverPi >= 1.0;  // tan x = -1 / tan(x - pi/2)
  const double k = upper ? 2.0 : 0.0;
  const double z = ((x - k * kDp1) - k * kDp2) - k * kDp3;
  const double zz = z * z;
  double t = z;
  if (zz > 1e-14) {
    const double p =
        (-1.30936939181383777646e4 * zz + 1.15351664838587416140e6) * zz - 1.79565251976484877988e7;
    const double q = (((zz + 1.36812963470692954678e4) * zz - 1.32089234440210967447e6) * zz +
                      2.50083801823357915839e7) *
                         zz -
                     5.38695755929454629881e7;
    t = z + z * (zz * p / q);
  }
  return upper ? -1.0 / t : t;
}

}  // namespace vgm::internal
