// CAHV / CAHVOR / CAHVORE projection (rover-frame point -> pixel) and its inverse (pixel -> ray).
//
// The equations are Gennery's (IJCV 68(3), 2006) as JPL's cmod code implements them
// (cmod_cahv.c, cmod_cahvor.c, cmod_cahvore.c). The functions are templated on the scalar so
// that Ceres can differentiate them; iterations run to full double precision and branch only
// on the scalar part, so derivatives are those of the converged
// solution. `m` is the flat parameter array of camera_model.h.
//
// Frames, units, pixel convention and names: docs/conventions.md.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <type_traits>
#include <vector>

#include "vgm/camera/camera_model.h"
#include "vgm/camera/internal/elementary.h"
#include "vgm/common/status.h"

namespace vgm {

enum class CameraResult {
  kOk = 0,
  kBehindCamera,   // the point (or pixel ray) is behind the camera
  kOutsideDomain,  // beyond the model's field of view (e.g. theta * linearity >= pi/2)
  kNoConvergence,  // the Newton iteration did not converge (e.g. a point inside the pupil)
};

const char* CameraResultMessage(CameraResult result);

// The double value of a scalar, for branching; specialised for ceres::Jet where Jets are used.
template <typename T>
struct ScalarValue {
  static double Get(const T& x) { return static_cast<double>(x); }
};
template <typename T>
double ValueOf(const T& x) {
  return ScalarValue<T>::Get(x);
}

namespace internal {

inline constexpr int kMaxNewtonIterations = 100;
// Newton converges quadratically here: once an update is below 1e-9 the error left after it is
// ~1e-18, below double rounding (cmod stops at 1e-8, leaving ~1e-16).
inline constexpr double kNewtonTolerance = 1e-9;
inline constexpr double kSmallAngle = 1e-8;  // cmod's on-axis threshold for theta
// The entrance-pupil angle: f(theta) = zeta sin - lambda cos - (theta - sin) poly has
// |f'' / 2 f'| below |E| / rho (well under 1), so once an update is below 1e-6 rad the angle is
// within 1e-12 rad, ~1e-9 px at a fisheye's focal length.
inline constexpr double kPupilTolerance = 1e-6;
inline constexpr double kPi = 3.14159265358979323846;

template <typename T>
T Dot3(const T* a, const T* b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

template <typename T>
void Cross3(const T* a, const T* b, T* out) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

// atan2(y, x) for y >= 0, and tan on [0, pi/2): libm's for Jets, vgm's faster ones for doubles
// (internal/elementary.h).
template <typename T>
T Atan2Upper(const T& y, const T& x) {
  using std::atan2;
  return atan2(y, x);
}
inline double Atan2Upper(double y, double x) { return AtanUpper(y, x); }
template <typename T>
T TanBelowPole(const T& x) {
  using std::tan;
  return tan(x);
}
inline double TanBelowPole(double x) { return TanFirstQuadrant(x); }

// (cos t, sin t) -> (cos(t - d), sin(t - d)), the angle now `theta`. A Newton update below 0.01
// rad rotates by cos d and sin d's series (their first omitted terms are below 3e-18); a larger
// one recomputes them.
template <typename T>
void RotateBy(const T& d, T* cos_t, T* sin_t, const T& theta) {
  using std::cos;
  using std::sin;
  if (std::abs(ValueOf(d)) >= 1e-2) {
    *cos_t = cos(theta);
    *sin_t = sin(theta);
    return;
  }
  const T d2 = d * d;
  const T cos_d = T(1.0) - d2 * (T(0.5) - d2 * (T(1.0 / 24) - d2 * T(1.0 / 720)));
  const T sin_d = d * (T(1.0) - d2 * (T(1.0 / 6) - d2 * T(1.0 / 120)));
  const T c = *cos_t * cos_d + *sin_t * sin_d;
  *sin_t = *sin_t * cos_d - *cos_t * sin_d;
  *cos_t = c;
}

// chi(theta) for a CAHVORE linearity: tan(L theta)/L, sin(L theta)/L, or theta when L = 0.
template <typename T>
T ChiOfTheta(const T& theta, const T& linearity) {
  using std::sin;
  const double l = ValueOf(linearity);
  if (l > 1e-15) return TanBelowPole(linearity * theta) / linearity;
  if (l < -1e-15) return sin(linearity * theta) / linearity;
  return theta;
}

}  // namespace internal

// Projects p_Rover through the model into uv = (column, row). Returns kOk or why not; `uv` is
// written only on success and is then always finite.
template <typename T>
CameraResult ProjectToPixel(CameraModelKind kind, const T* m, const T* p_Rover, T* uv) {
  using std::abs;
  using std::atan2;
  using std::cos;
  using std::sin;
  using std::sqrt;
  using namespace internal;  // NOLINT(google-build-using-namespace)
  const T* c = m + kParamC;
  const T* a = m + kParamA;
  const T* h = m + kParamH;
  const T* v = m + kParamV;
  const T* o = m + kParamO;
  const T* r = m + kParamR;
  const T* e = m + kParamE;

  const T pc[3] = {p_Rover[0] - c[0], p_Rover[1] - c[1], p_Rover[2] - c[2]};
  T rp[3] = {pc[0], pc[1], pc[2]};
  if (kind != CameraModelKind::kCahv) {
    const T zeta = Dot3(pc, o);
    const T lambda3[3] = {pc[0] - zeta * o[0], pc[1] - zeta * o[1], pc[2] - zeta * o[2]};
    const T lambda_sq = Dot3(lambda3, lambda3);
    if (kind == CameraModelKind::kCahvor) {
      if (!(ValueOf(zeta) > 0.0)) return CameraResult::kBehindCamera;
      const T tau = lambda_sq / (zeta * zeta);
      const T mu = r[0] + r[1] * tau + r[2] * tau * tau;
      for (int k = 0; k < 3; ++k) rp[k] = pc[k] + mu * lambda3[k];
    } else {
      // lambda is 0 on the axis; sqrt's derivative is infinite there, so keep it out of the
      // expression tree in that case (the small-angle branch below does not need it).
      const double lambda_value = std::sqrt(ValueOf(lambda_sq));
      const T lambda = lambda_value > 0.0 ? T(sqrt(lambda_sq)) : T(0.0);
      T theta = Atan2Upper(lambda, zeta);
      const T& linearity = m[kParamLinearity];
      const bool has_pupil_motion =
          ValueOf(e[0]) != 0.0 || ValueOf(e[1]) != 0.0 || ValueOf(e[2]) != 0.0;
      // Solve zeta sin(theta) - lambda cos(theta) = (theta - sin(theta)) (e0 + e1 t^2 + e2 t^4)
      // for the incoming ray's angle. With E = 0 the start is the solution; a Jet still iterates
      // so that its derivative with respect to E is carried.
      if (has_pupil_motion || !std::is_same_v<T, double>) {
        // cos and sin of the start angle are zeta / rho and lambda / rho; each Newton step then
        // rotates them by the (small) update, by its series, instead of calling cos and sin.
        const T rho = sqrt(zeta * zeta + lambda_sq);
        if (!(ValueOf(rho) > 0.0)) return CameraResult::kNoConvergence;
        T cos_t = zeta / rho;
        T sin_t = lambda / rho;
        bool converged = false;
        for (int n = 0; n < kMaxNewtonIterations; ++n) {
          const T theta2 = theta * theta;
          const T poly = e[0] + e[1] * theta2 + e[2] * theta2 * theta2;
          const T dpoly = T(2.0) * e[1] * theta + T(4.0) * e[2] * theta2 * theta;
          const T upsilon =
              zeta * cos_t + lambda * sin_t - (T(1.0) - cos_t) * poly - (theta - sin_t) * dpoly;
          if (!(abs(ValueOf(upsilon)) > 1e-300)) return CameraResult::kNoConvergence;
          const T dtheta = (zeta * sin_t - lambda * cos_t - (theta - sin_t) * poly) / upsilon;
          theta -= dtheta;
          if (!std::isfinite(ValueOf(theta))) return CameraResult::kNoConvergence;
          if (abs(ValueOf(dtheta)) < kPupilTolerance) {
            converged = true;
            break;
          }
          RotateBy(dtheta, &cos_t, &sin_t, theta);
        }
        if (!converged) return CameraResult::kNoConvergence;
      }
      const double theta_value = ValueOf(theta);
      // Straight behind (within rounding of theta = pi) the image direction is undefined.
      if (theta_value < 0.0 || theta_value > kPi - 1e-9) return CameraResult::kOutsideDomain;
      if (theta_value * abs(ValueOf(linearity)) >= kPi / 2 - 1e-15) {
        return CameraResult::kOutsideDomain;
      }
      if (theta_value >= kSmallAngle) {
        const T chi = ChiOfTheta(theta, linearity);
        const T chi2 = chi * chi;
        const T zetap = lambda / chi;
        const T mu = r[0] + r[1] * chi2 + r[2] * chi2 * chi2;
        for (int k = 0; k < 3; ++k) rp[k] = zetap * o[k] + (T(1.0) + mu) * lambda3[k];
      }
    }
  }
  const T alpha = Dot3(rp, a);
  if (!(ValueOf(alpha) > 0.0)) return CameraResult::kBehindCamera;
  uv[0] = Dot3(rp, h) / alpha;
  uv[1] = Dot3(rp, v) / alpha;
  if (!std::isfinite(ValueOf(uv[0])) || !std::isfinite(ValueOf(uv[1]))) {
    return CameraResult::kOutsideDomain;
  }
  return CameraResult::kOk;
}

// The ray that images at uv: its origin (the entrance pupil, which moves along O with the ray's
// angle for CAHVORE) and its unit direction, both in the rover frame.
template <typename T>
CameraResult PixelToRay(CameraModelKind kind, const T* m, const T* uv, T* origin_Rover,
                        T* direction_Rover) {
  using std::abs;
  using std::asin;
  using std::atan;
  using std::cos;
  using std::sin;
  using std::sqrt;
  using namespace internal;  // NOLINT(google-build-using-namespace)
  const T* c = m + kParamC;
  const T* a = m + kParamA;
  const T* h = m + kParamH;
  const T* v = m + kParamV;
  const T* o = m + kParamO;
  const T* r = m + kParamR;
  const T* e = m + kParamE;

  // The CAHV ray: (V - y A) x (H - x A), scaled so that it points along +A.
  const T vy[3] = {v[0] - uv[1] * a[0], v[1] - uv[1] * a[1], v[2] - uv[1] * a[2]};
  const T hx[3] = {h[0] - uv[0] * a[0], h[1] - uv[0] * a[1], h[2] - uv[0] * a[2]};
  T w[3];
  Cross3(vy, hx, w);
  T vxh[3];
  Cross3(v, h, vxh);
  const T avh = Dot3(a, vxh);
  if (!(abs(ValueOf(avh)) > 1e-300)) return CameraResult::kOutsideDomain;
  const T rp[3] = {w[0] / avh, w[1] / avh, w[2] / avh};

  for (int k = 0; k < 3; ++k) origin_Rover[k] = c[k];
  if (kind == CameraModelKind::kCahv) {
    const T norm = sqrt(Dot3(rp, rp));
    for (int k = 0; k < 3; ++k) direction_Rover[k] = rp[k] / norm;
    return CameraResult::kOk;
  }

  const T zetap = Dot3(rp, o);
  if (!(ValueOf(zetap) > 0.0)) return CameraResult::kOutsideDomain;
  const T lambdap3[3] = {rp[0] - zetap * o[0], rp[1] - zetap * o[1], rp[2] - zetap * o[2]};
  const T lambdap_sq = Dot3(lambdap3, lambdap3);
  if (!(ValueOf(lambdap_sq) > 0.0)) {  // exactly on the optical axis
    const T norm = sqrt(Dot3(o, o));
    for (int k = 0; k < 3; ++k) direction_Rover[k] = o[k] / norm;
    return CameraResult::kOk;
  }
  const T lambdap = sqrt(lambdap_sq);
  const T chip = lambdap / zetap;

  // Undo the radial distortion: (1 + r0) chi + r1 chi^3 + r2 chi^5 = chi'.
  T chi = chip;
  bool converged = false;
  for (int n = 0; n < kMaxNewtonIterations; ++n) {
    const T chi2 = chi * chi;
    const T deriv = (T(1.0) + r[0]) + T(3.0) * r[1] * chi2 + T(5.0) * r[2] * chi2 * chi2;
    if (!(abs(ValueOf(deriv)) > 1e-300)) return CameraResult::kNoConvergence;
    const T dchi =
        ((T(1.0) + r[0]) * chi + r[1] * chi2 * chi + r[2] * chi2 * chi2 * chi - chip) / deriv;
    chi -= dchi;
    if (!std::isfinite(ValueOf(chi))) return CameraResult::kNoConvergence;
    if (abs(ValueOf(dchi)) < kNewtonTolerance * (1.0 + abs(ValueOf(chi)))) {
      converged = true;
      break;
    }
  }
  if (!converged || !(ValueOf(chi) > 0.0)) return CameraResult::kNoConvergence;

  // The incoming ray's angle from the optical axis.
  T theta;
  T linearity = kind == CameraModelKind::kCahvore ? m[kParamLinearity] : T(1.0);
  const double l = ValueOf(linearity);
  if (l < -1e-15) {
    const T s = linearity * chi;
    if (!(abs(ValueOf(s)) <= 1.0)) return CameraResult::kOutsideDomain;
    theta = asin(s) / linearity;
  } else if (l > 1e-15) {
    theta = atan(linearity * chi) / linearity;
  } else {
    theta = chi;
  }
  if (!(ValueOf(theta) < kPi)) return CameraResult::kOutsideDomain;

  const T sin_t = sin(theta);
  const T cos_t = cos(theta);
  for (int k = 0; k < 3; ++k) {
    direction_Rover[k] = sin_t * lambdap3[k] / lambdap + cos_t * o[k];
  }
  // Unit even when the file's O is unit only to its printed digits (cmod uses O as given).
  const T norm = sqrt(Dot3(direction_Rover, direction_Rover));
  for (int k = 0; k < 3; ++k) direction_Rover[k] /= norm;
  if (kind == CameraModelKind::kCahvore) {
    const T theta2 = theta * theta;
    // (theta / sin(theta) - 1), by its series where the quotient would lose digits.
    const T excess = ValueOf(theta) < 1e-4 ? theta2 / T(6.0) + T(7.0 / 360.0) * theta2 * theta2
                                           : theta / sin_t - T(1.0);
    const T shift = excess * (e[0] + e[1] * theta2 + e[2] * theta2 * theta2);
    for (int k = 0; k < 3; ++k) origin_Rover[k] += shift * o[k];
  }
  return CameraResult::kOk;
}

// ---- Double-precision conveniences -----------------------------------------------------------

struct Ray {
  Eigen::Vector3d origin_Rover;
  Eigen::Vector3d direction_Rover;  // unit
};

StatusOr<Eigen::Vector2d> ProjectToPixel(const CameraModel& model, const Eigen::Vector3d& p_Rover);
StatusOr<Ray> PixelToRay(const CameraModel& model, const Eigen::Vector2d& uv);

// Projects many points (columns of p_Rover) at once; uv->col(i) is written where
// results[i] is kOk. Returns how many points could not be projected.
int ProjectToPixels(const CameraModel& model, const Eigen::Matrix3Xd& p_Rover, Eigen::Matrix2Xd* uv,
                    std::vector<CameraResult>* results);

// Projection with its first derivatives (automatic differentiation, exact to rounding):
// duv_dp with respect to the point, duv_dparams with respect to the model's NumParams()
// parameters in the flat order of camera_model.h.
struct ProjectionJacobians {
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 3> duv_dp;
  Eigen::Matrix<double, 2, Eigen::Dynamic> duv_dparams;
};
StatusOr<ProjectionJacobians> ProjectWithJacobians(const CameraModel& model,
                                                   const Eigen::Vector3d& p_Rover);

// The ray's derivatives with respect to the pixel (3x2 each).
struct RayJacobians {
  Ray ray;
  Eigen::Matrix<double, 3, 2> dorigin_duv;
  Eigen::Matrix<double, 3, 2> ddirection_duv;
};
StatusOr<RayJacobians> PixelToRayWithJacobians(const CameraModel& model, const Eigen::Vector2d& uv);

}  // namespace vgm
