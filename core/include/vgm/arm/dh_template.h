// Forward kinematics templated on the scalar, over a flat parameter array, so that Ceres can
// differentiate the tool position with respect to the arm's own parameters (DHTune).
//
// Layout: base x y z roll pitch yaw (6), then per joint a alpha d theta_offset (4 each), then
// the tool point x y z in the last link frame (3): 6 + 4 N + 3 parameters.
#pragma once

#include <cmath>
#include <vector>

#include "vgm/arm/dh_chain.h"

namespace vgm {

inline constexpr int kArmBaseParams = 6;
inline constexpr int kArmParamsPerJoint = 4;
inline int NumArmParams(int num_joints) { return kArmBaseParams + kArmParamsPerJoint * num_joints + 3; }

std::vector<double> ArmToParams(const ArmModel& arm);
// The same arm (names, limits, normal) with the geometry from `params`.
ArmModel ArmFromParams(const ArmModel& like, const double* params);

namespace internal {

// out = R * in for a row-major 3x3 rotation.
template <typename T>
void Rotate(const T* r, const T* in, T* out) {
  for (int i = 0; i < 3; ++i) out[i] = r[3 * i] * in[0] + r[3 * i + 1] * in[1] + r[3 * i + 2] * in[2];
}

}  // namespace internal

// The tool point in the rover frame for joint angles q (double: they are measurements).
template <typename T>
void DhToolPosition(int num_joints, const T* params, const double* q, T* p_Rover) {
  using std::cos;
  using std::sin;
  // Walk from the tool point back to the base: p_{i-1} = Rz(theta) (Tz(d) Tx(a) Rx(alpha) p_i).
  T p[3] = {params[kArmBaseParams + kArmParamsPerJoint * num_joints],
            params[kArmBaseParams + kArmParamsPerJoint * num_joints + 1],
            params[kArmBaseParams + kArmParamsPerJoint * num_joints + 2]};
  for (int i = num_joints - 1; i >= 0; --i) {
    const T* link = params + kArmBaseParams + kArmParamsPerJoint * i;
    const T& a = link[0];
    const T& alpha = link[1];
    const T& d = link[2];
    const T theta = link[3] + T(q[i]);
    const T ca = cos(alpha), sa = sin(alpha);
    // Rx(alpha) p, then + (a, 0, d), then Rz(theta).
    const T x = p[0] + a;
    const T y = ca * p[1] - sa * p[2];
    const T z = sa * p[1] + ca * p[2] + d;
    const T ct = cos(theta), st = sin(theta);
    p[0] = ct * x - st * y;
    p[1] = st * x + ct * y;
    p[2] = z;
  }
  // Base: Rz(yaw) Ry(pitch) Rx(roll) p + xyz.
  const T& roll = params[3];
  const T& pitch = params[4];
  const T& yaw = params[5];
  const T cr = cos(roll), sr = sin(roll), cp = cos(pitch), sp = sin(pitch), cy = cos(yaw),
          sy = sin(yaw);
  const T r[9] = {cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,
                  sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
                  -sp,     cp * sr,                cp * cr};
  T out[3];
  internal::Rotate(r, p, out);
  for (int k = 0; k < 3; ++k) p_Rover[k] = out[k] + params[k];
}

}  // namespace vgm
