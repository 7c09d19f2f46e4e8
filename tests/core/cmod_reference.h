// An independent, deliberately plain transcription of the CAHV/CAHVOR/CAHVORE equations as
// JPL's cmod code states them (cmod_cahv.c, cmod_cahvor.c, cmod_cahvore.c; Gennery 2006), in
// long double, with cmod's own structure: CAHVOR projects in closed form and unprojects by
// Newton on cmod's distortion factor; CAHVORE iterates on theta (projection) and chi
// (unprojection). It shares no code with vgm's templates; tests compare the two.
#pragma once

#include <cmath>
#include <optional>

#include "vgm/camera/camera_model.h"

namespace vgm::testing {

using Real = long double;
struct V3 {
  Real x, y, z;
};
inline V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V3 operator*(Real s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
inline Real Dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline V3 Cross(V3 a, V3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline Real Mag(V3 a) { return std::sqrt(Dot(a, a)); }
inline V3 L(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

struct RefPixel {
  Real u, v;
};
struct RefRay {
  V3 origin, direction;
};

inline std::optional<RefPixel> RefProject(const CameraModel& m, const Eigen::Vector3d& p3) {
  const V3 c = L(m.c), a = L(m.a), h = L(m.h), v = L(m.v), o = L(m.o);
  const Real r0 = m.r[0], r1 = m.r[1], r2 = m.r[2];
  const V3 p_c = L(p3) - c;
  V3 rp = p_c;
  if (m.kind == CameraModelKind::kCahvor) {
    // cmod_cahvor_3d_to_2d: omega, lambda, tau, mu; pp = p_c + mu lambda.
    const Real omega = Dot(p_c, o);
    if (omega <= 0) return std::nullopt;
    const V3 lambda = p_c - omega * o;
    const Real tau = Dot(lambda, lambda) / (omega * omega);
    const Real mu = r0 + (r1 * tau) + (r2 * tau * tau);
    rp = p_c + mu * lambda;
  } else if (m.kind == CameraModelKind::kCahvore) {
    const Real e0 = m.e[0], e1 = m.e[1], e2 = m.e[2];
    const Real lin = m.linearity;
    const Real zeta = Dot(p_c, o);
    const V3 lambda3 = p_c - zeta * o;
    const Real lambda = Mag(lambda3);
    Real theta = std::atan2(lambda, zeta);
    for (int n = 0; n < 200; ++n) {
      const Real ct = std::cos(theta), st = std::sin(theta);
      const Real t2 = theta * theta, t3 = t2 * theta, t4 = t3 * theta;
      const Real upsilon = zeta * ct + lambda * st - (1 - ct) * (e0 + e1 * t2 + e2 * t4) -
                           (theta - st) * (2 * e1 * theta + 4 * e2 * t3);
      const Real dtheta =
          (zeta * st - lambda * ct - (theta - st) * (e0 + e1 * t2 + e2 * t4)) / upsilon;
      theta -= dtheta;
      if (std::fabs(dtheta) < 1e-19L) break;
    }
    if (theta * std::fabs(lin) >= M_PIl / 2) return std::nullopt;
    if (theta > 0) {  // exact on-axis: rp = p_c
      Real chi;
      if (lin < 0)
        chi = std::sin(lin * theta) / lin;
      else if (lin > 0)
        chi = std::tan(lin * theta) / lin;
      else
        chi = theta;
      const Real zetap = lambda / chi;
      const Real mu = r0 + r1 * chi * chi + r2 * chi * chi * chi * chi;
      rp = zetap * o + (1 + mu) * lambda3;
    }
  }
  const Real alpha = Dot(rp, a);
  if (alpha <= 0) return std::nullopt;
  return RefPixel{Dot(rp, h) / alpha, Dot(rp, v) / alpha};
}

inline std::optional<RefRay> RefUnproject(const CameraModel& m, const Eigen::Vector2d& uv) {
  const V3 c = L(m.c), a = L(m.a), h = L(m.h), v = L(m.v), o = L(m.o);
  const Real r0 = m.r[0], r1 = m.r[1], r2 = m.r[2];
  const Real x = uv.x(), y = uv.y();
  // cmod_cahv_2d_to_3d: the ray (V - yA) x (H - xA), signed to point along +A.
  const V3 f = v - y * a, g = h - x * a;
  V3 rr = Cross(f, g);
  const Real sgn = Dot(a, Cross(v, h)) < 0 ? -1 : 1;
  rr = (sgn / Mag(rr)) * rr;
  if (m.kind == CameraModelKind::kCahv) return RefRay{c, rr};
  if (m.kind == CameraModelKind::kCahvor) {
    // cmod_cahvor_2d_to_3d: solve for mu with Newton's method on the polynomial in u.
    const Real omega = Dot(rr, o);
    const V3 lambda = rr - omega * o;
    const Real tau = Dot(lambda, lambda) / (omega * omega);
    const Real k1 = 1 + r0, k3 = r1 * tau, k5 = r2 * tau * tau;
    Real mu = r0 + k3 + k5;
    Real u = 1 - mu;
    for (int i = 0; i < 200; ++i) {
      const Real u2 = u * u;
      const Real poly = ((k5 * u2 + k3) * u2 + k1) * u - 1;
      const Real deriv = (5 * k5 * u2 + 3 * k3) * u2 + k1;
      const Real du = poly / deriv;
      u -= du;
      if (std::fabs(du) < 1e-20L) break;
    }
    mu = 1 - u;
    V3 pp = rr - mu * lambda;
    return RefRay{c, (1 / Mag(pp)) * pp};
  }
  // cmod_cahvore_2d_to_3d_general.
  const Real e0 = m.e[0], e1 = m.e[1], e2 = m.e[2];
  const Real lin = m.linearity;
  const V3 w3 = Cross(f, g);
  const Real avh1 = 1 / Dot(a, Cross(v, h));
  const V3 rp = avh1 * w3;
  const Real zetap = Dot(rp, o);
  const V3 lambdap3 = rp - zetap * o;
  const Real lambdap = Mag(lambdap3);
  const Real chip = lambdap / zetap;
  if (chip == 0) return RefRay{c, o};
  Real chi = chip;
  for (int n = 0; n < 200; ++n) {
    const Real c2 = chi * chi, c3 = c2 * chi, c4 = c3 * chi, c5 = c4 * chi;
    const Real deriv = (1 + r0) + 3 * r1 * c2 + 5 * r2 * c4;
    const Real dchi = ((1 + r0) * chi + r1 * c3 + r2 * c5 - chip) / deriv;
    chi -= dchi;
    if (std::fabs(dchi) < 1e-20L) break;
  }
  Real theta;
  if (lin < 0)
    theta = std::asin(lin * chi) / lin;
  else if (lin > 0)
    theta = std::atan(lin * chi) / lin;
  else
    theta = chi;
  const Real t2 = theta * theta, t4 = t2 * t2;
  const Real s = (theta / std::sin(theta) - 1) * (e0 + e1 * t2 + e2 * t4);
  const V3 cp = c + s * o;
  const V3 ri = std::sin(theta) * ((1 / lambdap) * lambdap3) + std::cos(theta) * o;
  return RefRay{cp, ri};
}

}  // namespace vgm::testing
