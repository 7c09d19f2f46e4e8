#include "vgm/camera/projection.h"

#include <cstdio>

namespace vgm {
namespace {

// ---- CAHVORE in blocks of four points ---------------------------------------------------------
// ProjectToPixel's double path for CAHVORE, the same operations in the same order on four
// points at once (GCC vector extensions; with GCC an AVX2 clone is chosen at load time where
// the CPU has it), so that each result is bit for bit the one-point result. A lane that would
// leave the common path (a cmod error, the small-angle branch, a Newton update large enough to
// need cos and sin) is handed back and projected on its own.
using V4 = double __attribute__((vector_size(32)));
using M4 = long long __attribute__((vector_size(32)));
// The helpers are inlined into each clone of ProjectCahvore4, so that the AVX2 one is AVX2
// throughout; no V4 crosses a call out of this file, so the ABI note GCC makes about them (at
// the end of the file, hence for the whole file) does not apply.
#pragma GCC diagnostic ignored "-Wpsabi"
#define VGM_LANES __attribute__((always_inline)) inline
#if defined(__clang__)
#define VGM_CLONES  // clang refuses the helpers' vectors across clones: one baseline version
#else
#define VGM_CLONES __attribute__((target_clones("avx2", "default")))
#endif

VGM_LANES V4 Splat(double x) { return V4{x, x, x, x}; }
VGM_LANES V4 Abs(V4 x) { return x < 0.0 ? -x : x; }
VGM_LANES bool Any(M4 m) { return (m[0] | m[1] | m[2] | m[3]) != 0; }
VGM_LANES M4 Finite(V4 x) { return (x - x) == 0.0; }  // NaN and infinities give NaN

VGM_LANES V4 AtanUpper4(V4 y, V4 x) {
  constexpr double kPiOver2 = 1.57079632679489661923;
  constexpr double kPiOver4 = 0.785398163397448309616;
  constexpr double kMoreBits = 6.123233995736765886130e-17;
  constexpr double kTan3PiOver8 = 2.41421356237309504880;
  const V4 ax = Abs(x);
  const M4 big = y > kTan3PiOver8 * ax;
  const M4 mid = ~big & (y > 0.66 * ax);
  const V4 t = big ? -ax / y : (mid ? (y - ax) / (y + ax) : y / ax);
  const V4 base = big ? Splat(kPiOver2) : (mid ? Splat(kPiOver4) : Splat(0.0));
  const V4 extra = big ? Splat(kMoreBits) : (mid ? Splat(0.5 * kMoreBits) : Splat(0.0));
  const V4 z = t * t;
  const V4 p = (((-8.750608600031904122785e-1 * z - 1.615753718733365076637e1) * z -
                 7.500855792314704667340e1) *
                    z -
                1.228866684490136173410e2) *
                   z -
               6.485021904942025371773e1;
  const V4 q = ((((z + 2.485846490142306297962e1) * z + 1.650270098316988542046e2) * z +
                 4.328810604912902668951e2) *
                    z +
                4.853903996359136964868e2) *
                   z +
               1.945506571482613964425e2;
  const V4 atan_t = base + (t * z * p / q + extra + t);
  const V4 r = x < 0.0 ? internal::kPi - atan_t : atan_t;
  return y == 0.0 ? (x < 0.0 ? Splat(internal::kPi) : Splat(0.0)) : r;
}

VGM_LANES V4 TanFirstQuadrant4(V4 x) {
  constexpr double kDp1 = 7.853981554508209228515625e-1;
  constexpr double kDp2 = 7.94662735614792836714e-9;
  constexpr double kDp3 = 3.06161699786838294307e-17;
  constexpr double kFourOverPi = 1.27323954473516268615;
  const M4 upper = x * kFourOverPi >= 1.0;
  const V4 k = upper ? Splat(2.0) : Splat(0.0);
  const V4 z = ((x - k * kDp1) - k * kDp2) - k * kDp3;
  const V4 zz = z * z;
  const V4 p =
      (-1.30936939181383777646e4 * zz + 1.15351664838587416140e6) * zz - 1.79565251976484877988e7;
  const V4 q = (((zz + 1.36812963470692954678e4) * zz - 1.32089234440210967447e6) * zz +
                2.50083801823357915839e7) *
                   zz -
               5.38695755929454629881e7;
  const V4 t = zz > 1e-14 ? z + z * (zz * p / q) : z;
  return upper ? -1.0 / t : t;
}

// Projects the four points p (3 x 4, column-major) into uv (2 x 4); returns the lanes that must
// be projected on their own (bit i: point i), whose uv is left unspecified.
VGM_CLONES unsigned ProjectCahvore4(const double* m, bool pupil_moves, const double* p,
                                    double* uv) {
  using internal::kPi;
  const double* c = m + kParamC;
  const double* a = m + kParamA;
  const double* h = m + kParamH;
  const double* v = m + kParamV;
  const double* o = m + kParamO;
  const double* r = m + kParamR;
  const double* e = m + kParamE;
  const double linearity = m[kParamLinearity];
  V4 pc[3];
  for (int k = 0; k < 3; ++k) pc[k] = V4{p[k], p[3 + k], p[6 + k], p[9 + k]} - c[k];
  const V4 zeta = pc[0] * o[0] + pc[1] * o[1] + pc[2] * o[2];
  V4 lambda3[3];
  for (int k = 0; k < 3; ++k) lambda3[k] = pc[k] - zeta * o[k];
  const V4 lambda_sq = lambda3[0] * lambda3[0] + lambda3[1] * lambda3[1] + lambda3[2] * lambda3[2];
  V4 lambda;
  for (int i = 0; i < 4; ++i) lambda[i] = lambda_sq[i] > 0.0 ? std::sqrt(lambda_sq[i]) : 0.0;
  V4 theta = AtanUpper4(lambda, zeta);
  M4 bad = M4{0, 0, 0, 0};
  if (pupil_moves) {
    const V4 rho_sq = zeta * zeta + lambda_sq;
    V4 rho;
    for (int i = 0; i < 4; ++i) rho[i] = std::sqrt(rho_sq[i]);
    bad |= ~(rho > 0.0);
    V4 cos_t = zeta / rho;
    V4 sin_t = lambda / rho;
    M4 active = ~bad;
    M4 converged = M4{0, 0, 0, 0};
    for (int n = 0; n < internal::kMaxNewtonIterations && Any(active); ++n) {
      const V4 theta2 = theta * theta;
      const V4 poly = e[0] + e[1] * theta2 + e[2] * theta2 * theta2;
      const V4 dpoly = 2.0 * e[1] * theta + 4.0 * e[2] * theta2 * theta;
      const V4 upsilon =
          zeta * cos_t + lambda * sin_t - (1.0 - cos_t) * poly - (theta - sin_t) * dpoly;
      bad |= active & ~(Abs(upsilon) > 1e-300);
      active &= ~bad;
      const V4 dtheta = (zeta * sin_t - lambda * cos_t - (theta - sin_t) * poly) / upsilon;
      theta = active ? theta - dtheta : theta;
      bad |= active & ~Finite(theta);
      active &= ~bad;
      const M4 done = active & (Abs(dtheta) < internal::kPupilTolerance);
      converged |= done;
      active &= ~done;
      bad |= active & (Abs(dtheta) >= 1e-2);  // RotateBy would call cos and sin
      active &= ~bad;
      const V4 d2 = dtheta * dtheta;
      const V4 cos_d = 1.0 - d2 * (0.5 - d2 * (1.0 / 24 - d2 * (1.0 / 720)));
      const V4 sin_d = dtheta * (1.0 - d2 * (1.0 / 6 - d2 * (1.0 / 120)));
      const V4 cos_next = cos_t * cos_d + sin_t * sin_d;
      const V4 sin_next = sin_t * cos_d - cos_t * sin_d;
      cos_t = active ? cos_next : cos_t;
      sin_t = active ? sin_next : sin_t;
    }
    bad |= ~converged;
  }
  bad |= (theta < 0.0) | (theta > kPi - 1e-9) | (theta < internal::kSmallAngle);
  bad |= theta * std::abs(linearity) >= kPi / 2 - 1e-15;
  const V4 chi = linearity > 1e-15 ? TanFirstQuadrant4(linearity * theta) / linearity : theta;
  const V4 chi2 = chi * chi;
  const V4 zetap = lambda / chi;
  const V4 mu = r[0] + r[1] * chi2 + r[2] * chi2 * chi2;
  V4 rp[3];
  for (int k = 0; k < 3; ++k) rp[k] = zetap * o[k] + (1.0 + mu) * lambda3[k];
  const V4 alpha = rp[0] * a[0] + rp[1] * a[1] + rp[2] * a[2];
  bad |= ~(alpha > 0.0);
  const V4 u = (rp[0] * h[0] + rp[1] * h[1] + rp[2] * h[2]) / alpha;
  const V4 w = (rp[0] * v[0] + rp[1] * v[1] + rp[2] * v[2]) / alpha;
  bad |= ~Finite(u) | ~Finite(w);
  unsigned lanes = 0;
  for (int i = 0; i < 4; ++i) {
    uv[2 * i] = u[i];
    uv[2 * i + 1] = w[i];
    if (bad[i]) lanes |= 1u << i;
  }
  return lanes;
}
#undef VGM_LANES
#undef VGM_CLONES

}  // namespace

const char* CameraResultMessage(CameraResult result) {
  switch (result) {
    case CameraResult::kOk:
      return "ok";
    case CameraResult::kBehindCamera:
      return "behind the camera";
    case CameraResult::kOutsideDomain:
      return "outside the camera model's field of view";
    case CameraResult::kNoConvergence:
      return "the camera model's iteration did not converge (too close to the camera?)";
  }
  return "unknown camera result";
}

namespace {

std::string FormatPoint(const double* p, int n) {
  std::string out = "(";
  char buffer[32];
  for (int i = 0; i < n; ++i) {
    std::snprintf(buffer, sizeof(buffer), "%s%.9g", i ? ", " : "", p[i]);
    out += buffer;
  }
  return out + ")";
}

}  // namespace

StatusOr<Eigen::Vector2d> ProjectToPixel(const CameraModel& model, const Eigen::Vector3d& p_Rover) {
  double params[kMaxCameraParams];
  model.ToParams(params);
  Eigen::Vector2d uv;
  const CameraResult result = ProjectToPixel(model.kind, params, p_Rover.data(), uv.data());
  if (result != CameraResult::kOk) {
    return NoSolution("point " + FormatPoint(p_Rover.data(), 3) +
                      " cannot be projected: " + CameraResultMessage(result));
  }
  return uv;
}

int ProjectToPixels(const CameraModel& model, const Eigen::Matrix3Xd& p_Rover, Eigen::Matrix2Xd* uv,
                    std::vector<CameraResult>* results) {
  double params[kMaxCameraParams];
  model.ToParams(params);
  const Eigen::Index n = p_Rover.cols();
  uv->resize(2, n);
  results->resize(static_cast<size_t>(n));
  int failures = 0;
  Eigen::Index i = 0;
  // The sine form of chi (negative linearity) stays on the one-point path.
  if (model.kind == CameraModelKind::kCahvore && params[kParamLinearity] >= -1e-15) {
    const bool pupil_moves =
        params[kParamE] != 0.0 || params[kParamE + 1] != 0.0 || params[kParamE + 2] != 0.0;
    for (; i + 4 <= n; i += 4) {
      const unsigned alone =
          ProjectCahvore4(params, pupil_moves, p_Rover.col(i).data(), uv->col(i).data());
      for (int k = 0; k < 4; ++k) {
        CameraResult result = CameraResult::kOk;
        if (alone & (1u << k)) {
          result =
              ProjectToPixel(model.kind, params, p_Rover.col(i + k).data(), uv->col(i + k).data());
        }
        (*results)[static_cast<size_t>(i + k)] = result;
        failures += result != CameraResult::kOk;
      }
    }
  }
  for (; i < n; ++i) {
    const CameraResult result =
        ProjectToPixel(model.kind, params, p_Rover.col(i).data(), uv->col(i).data());
    (*results)[static_cast<size_t>(i)] = result;
    failures += result != CameraResult::kOk;
  }
  return failures;
}

StatusOr<Ray> PixelToRay(const CameraModel& model, const Eigen::Vector2d& uv) {
  double params[kMaxCameraParams];
  model.ToParams(params);
  Ray ray;
  const CameraResult result = PixelToRay(model.kind, params, uv.data(), ray.origin_Rover.data(),
                                         ray.direction_Rover.data());
  if (result != CameraResult::kOk) {
    return NoSolution("pixel " + FormatPoint(uv.data(), 2) +
                      " has no ray: " + CameraResultMessage(result));
  }
  return ray;
}

}  // namespace vgm
