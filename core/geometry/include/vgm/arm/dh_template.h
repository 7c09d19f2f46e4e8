// Forward kinematics templated on the scalar, over a flat parameter array, so that Ceres can
// differentiate the tool position with respect to the arm's own parameters (DHTune).
//
// Layout: base x y z roll pitch yaw (6), then per joint a alpha d theta_offset (4 each), then
// the tool point x y z in the last link frame (3): 6 + 4 N + 3 parameters.
//
// Frames, units, pixel convention and names: docs/conventions.md.
#pragma once

#include <cmath>
#include <vector>

#include "vgm/arm/dh_chain.h"

namespace vgm {

inline constexpr int kArmBaseParams = 6;
inline constexpr int kArmParamsPerJoint = 4;
constexpr int NumArmParams(int num_joints) {
  return kArmBaseParams + kArmParamsPerJoint * num_joints + 3;
}

std::vector<double> ArmToParams(const ArmModel& arm);
// The same arm (names, limits, normal) with the geometry from `params`.
ArmModel ArmFromParams(const ArmModel& like, const double* params);

namespace internal {

// out = R * in for a row-major 3x3 rotation.
template <typename T>
void Rotate(const T* r, const T* in, T* out) {
  for (int i = 0; i < 3; ++i)
    out[i] = r[3 * i] * in[0] + r[3 * i + 1] * in[1] + r[3 * i + 2] * in[2];
}

// Rz(yaw) Ry(pitch) Rx(roll) from the base's roll, pitch, yaw (params[3..5]), row-major.
template <typename T>
void BaseRotation(const T* params, T* r) {
  using std::cos;
  using std::sin;
  const T cr = cos(params[3]), sr = sin(params[3]), cp = cos(params[4]), sp = sin(params[4]),
          cy = cos(params[5]), sy = sin(params[5]);
  const T values[9] = {cy * cp,
                       cy * sp * sr - sy * cr,
                       cy * sp * cr + sy * sr,
                       sy * cp,
                       sy * sp * sr + cy * cr,
                       sy * sp * cr - cy * sr,
                       -sp,
                       cp * sr,
                       cp * cr};
  for (int k = 0; k < 9; ++k) r[k] = values[k];
}

// Link i's transform Rz(theta) Tz(d) Tx(a) Rx(alpha) (theta = offset + q) from frame i to frame
// i-1: its rotation (row-major) and translation.
template <typename T, typename Q>
void LinkTransform(const T* link, const Q& q, T* rotation, T* translation) {
  using std::cos;
  using std::sin;
  const T theta = link[3] + q;
  const T ct = cos(theta), st = sin(theta), ca = cos(link[1]), sa = sin(link[1]);
  const T values[9] = {ct, -st * ca, st * sa, st, ct * ca, -ct * sa, T(0.0), sa, ca};
  for (int k = 0; k < 9; ++k) rotation[k] = values[k];
  translation[0] = link[0] * ct;
  translation[1] = link[0] * st;
  translation[2] = link[2];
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
  T r[9];
  internal::BaseRotation(params, r);
  T out[3];
  internal::Rotate(r, p, out);
  for (int k = 0; k < 3; ++k) p_Rover[k] = out[k] + params[k];
}

// Forward kinematics with the joint angles as scalars too, also returning each joint's axis and
// origin in the rover frame (joint i turns about z of frame i-1): what a compliance model needs.
template <typename T>
void DhForward(int num_joints, const T* params, const T* q, T* axes_Rover, T* origins_Rover,
               T* p_Rover) {
  T r[9];
  internal::BaseRotation(params, r);
  T t[3] = {params[0], params[1], params[2]};
  for (int i = 0; i < num_joints; ++i) {
    for (int k = 0; k < 3; ++k) {
      axes_Rover[3 * i + k] = r[3 * k + 2];
      origins_Rover[3 * i + k] = t[k];
    }
    T rl[9], tl[3];
    internal::LinkTransform(params + kArmBaseParams + kArmParamsPerJoint * i, q[i], rl, tl);
    T moved[3];
    internal::Rotate(r, tl, moved);
    for (int k = 0; k < 3; ++k) t[k] += moved[k];
    T product[9];
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) {
        product[3 * a + b] = r[3 * a] * rl[b] + r[3 * a + 1] * rl[3 + b] + r[3 * a + 2] * rl[6 + b];
      }
    }
    for (int k = 0; k < 9; ++k) r[k] = product[k];
  }
  const T* tool = params + kArmBaseParams + kArmParamsPerJoint * num_joints;
  T moved[3];
  internal::Rotate(r, tool, moved);
  for (int k = 0; k < 3; ++k) p_Rover[k] = t[k] + moved[k];
}

// The tool point of a compliant arm: each joint yields by compliance_i (rad per metre of lever)
// times the gravity torque of a unit mass at the tool, (z_i x (p - o_i)) . g, to first order.
// q may be scalars of the fit too (Q = T): a backlash model moves the links off the joints.
template <typename T, typename Q>
void DhToolPositionCompliant(int num_joints, const T* params, const T* compliance, const Q* q,
                             const double* gravity_Rover, T* p_Rover) {
  T axes[3 * kMaxJoints], origins[3 * kMaxJoints], p[3];
  T q_t[kMaxJoints] = {};
  for (int i = 0; i < num_joints; ++i) q_t[i] = T(q[i]);
  DhForward(num_joints, params, q_t, axes, origins, p);
  for (int i = 0; i < num_joints; ++i) {
    const T* z = axes + 3 * i;
    const T lever[3] = {p[0] - origins[3 * i], p[1] - origins[3 * i + 1],
                        p[2] - origins[3 * i + 2]};
    const T v[3] = {z[1] * lever[2] - z[2] * lever[1], z[2] * lever[0] - z[0] * lever[2],
                    z[0] * lever[1] - z[1] * lever[0]};
    const T torque = v[0] * gravity_Rover[0] + v[1] * gravity_Rover[1] + v[2] * gravity_Rover[2];
    q_t[i] += compliance[i] * torque;
  }
  DhForward(num_joints, params, q_t, axes, origins, p_Rover);
}

// DhToolPositionCompliant in doubles with its derivatives, from the chain's geometry rather than
// by differentiating the arithmetic: each parameter turns or shifts the links after it (a joint's
// angle turns them about its axis, d shifts them along it, and so on), which moves the tool point
// and, for a compliant arm, every later joint's gravity torque and so its yield. Column j of each
// output (3 rows, column-major) is the derivative of p_Rover with respect to params[j],
// compliance[j] or q[j]. Any derivative output may be null.
void DhToolPositionCompliantJacobian(int num_joints, const double* params, const double* compliance,
                                     const double* q, const double* gravity_Rover, double* p_Rover,
                                     double* dp_dparams, double* dp_dcompliance, double* dp_dq);

}  // namespace vgm
