#include "vgm/arm/dh_template.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace vgm {
namespace {

using Vec3 = Eigen::Vector3d;

// The chain's frames at one pose, in the rover frame.
struct ChainFrames {
  Vec3 z[kMaxJoints];  // joint i's axis: z of frame i-1
  Vec3 o[kMaxJoints];  // frame i-1's origin, on that axis
  Vec3 x[kMaxJoints];  // frame i's x axis, along which a_i shifts and about which alpha_i turns
  Vec3 e[kMaxJoints];  // frame i's origin
  Eigen::Matrix3d R_RoverLast;
  Vec3 roll_axis, pitch_axis, base;
  Vec3 p;  // the tool point
};

void ForwardFrames(int n, const double* params, const double* q, ChainFrames* f) {
  double r_base[9];
  internal::BaseRotation(params, r_base);
  Eigen::Matrix3d r = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(r_base);
  f->base = Vec3(params[0], params[1], params[2]);
  // R = Rz(yaw) Ry(pitch) Rx(roll): roll turns about R's x, pitch about Rz(yaw)'s y, yaw about z.
  f->roll_axis = r.col(0);
  f->pitch_axis = Vec3(-std::sin(params[5]), std::cos(params[5]), 0.0);
  Vec3 t = f->base;
  for (int i = 0; i < n; ++i) {
    f->z[i] = r.col(2);
    f->o[i] = t;
    double rl[9], tl[3];
    internal::LinkTransform(params + kArmBaseParams + kArmParamsPerJoint * i, q[i], rl, tl);
    t += r * Eigen::Map<const Vec3>(tl);
    r = r * Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(rl);
    f->x[i] = r.col(0);
    f->e[i] = t;
  }
  f->R_RoverLast = r;
  f->p = t + r * Eigen::Map<const Vec3>(params + kArmBaseParams + kArmParamsPerJoint * n);
}

// What parameter j does to the chain: turns (about axis u through c) or shifts (along u) every
// frame from the one whose axis is `first` on, and the tool point.
struct Motion {
  bool turns;
  Vec3 u, c;
  int first;
};

Motion ParamMotion(int n, const ChainFrames& f, int j) {
  if (j < 3) return {false, Vec3::Unit(j), Vec3::Zero(), 0};
  if (j == 3) return {true, f.roll_axis, f.base, 0};
  if (j == 4) return {true, f.pitch_axis, f.base, 0};
  if (j == 5) return {true, Vec3::UnitZ(), f.base, 0};
  const int i = (j - kArmBaseParams) / kArmParamsPerJoint;
  if (i >= n)
    return {false, f.R_RoverLast.col(j - kArmBaseParams - kArmParamsPerJoint * n), Vec3::Zero(), n};
  switch ((j - kArmBaseParams) % kArmParamsPerJoint) {
    case 0:  // a
      return {false, f.x[i], Vec3::Zero(), i + 1};
    case 1:  // alpha
      return {true, f.x[i], f.e[i], i + 1};
    case 2:  // d
      return {false, f.z[i], Vec3::Zero(), i + 1};
    default:  // theta offset
      return {true, f.z[i], f.o[i], i + 1};
  }
}

Vec3 PointRate(const Motion& m, const Vec3& p) { return m.turns ? m.u.cross(p - m.c) : m.u; }

}  // namespace

void DhToolPositionCompliantJacobian(int num_joints, const double* params, const double* compliance,
                                     const double* q, const double* gravity_Rover, double* p_Rover,
                                     double* dp_dparams, double* dp_dcompliance, double* dp_dq) {
  const int n = num_joints;
  const Eigen::Map<const Vec3> g(gravity_Rover);
  // First pass: the rigid arm at q, and each joint's gravity torque (z_i x (p - o_i)) . g.
  ChainFrames rigid;
  ForwardFrames(n, params, q, &rigid);
  Vec3 moment[kMaxJoints];
  double torque[kMaxJoints] = {}, q_yielded[kMaxJoints] = {};
  for (int i = 0; i < n; ++i) {
    moment[i] = rigid.z[i].cross(rigid.p - rigid.o[i]);
    torque[i] = g.dot(moment[i]);
    q_yielded[i] = q[i] + compliance[i] * torque[i];
  }
  // Second pass: the arm at the yielded angles.
  ChainFrames yielded;
  ForwardFrames(n, params, q_yielded, &yielded);
  Eigen::Map<Vec3>{p_Rover} = yielded.p;
  Vec3 dp_dyield[kMaxJoints];
  for (int i = 0; i < n; ++i) dp_dyield[i] = yielded.z[i].cross(yielded.p - yielded.o[i]);
  if (dp_dcompliance != nullptr) {
    for (int i = 0; i < n; ++i) Eigen::Map<Vec3>(dp_dcompliance + 3 * i) = dp_dyield[i] * torque[i];
  }
  // A parameter moves the tool point directly, and through every joint's torque: a frame it
  // moves rigidly turns that joint's moment with it (a shift leaves it); one before it sees the
  // tool point move.
  auto column = [&](int j) {
    const Motion at_rigid = ParamMotion(n, rigid, j);
    const Vec3 dp_rigid = PointRate(at_rigid, rigid.p);
    Vec3 dp = PointRate(ParamMotion(n, yielded, j), yielded.p);
    for (int i = 0; i < n; ++i) {
      double dtorque;
      if (i >= at_rigid.first) {
        dtorque = at_rigid.turns ? g.dot(at_rigid.u.cross(moment[i])) : 0.0;
      } else {
        dtorque = g.dot(rigid.z[i].cross(dp_rigid));
      }
      dp += dp_dyield[i] * (compliance[i] * dtorque);
    }
    return dp;
  };
  const int num_params = NumArmParams(n);
  for (int j = 0; j < num_params; ++j) {
    const bool is_angle =
        j >= kArmBaseParams && j < num_params - 3 && (j - kArmBaseParams) % kArmParamsPerJoint == 3;
    if (dp_dparams == nullptr && !(is_angle && dp_dq != nullptr)) continue;
    const Vec3 dp = column(j);
    if (dp_dparams != nullptr) Eigen::Map<Vec3>(dp_dparams + 3 * j) = dp;
    // A joint's angle adds to its offset.
    if (is_angle && dp_dq != nullptr) {
      Eigen::Map<Vec3>(dp_dq + 3 * ((j - kArmBaseParams) / kArmParamsPerJoint)) = dp;
    }
  }
}

std::vector<double> ArmToParams(const ArmModel& arm) {
  std::vector<double> p;
  p.reserve(static_cast<size_t>(NumArmParams(arm.NumJoints())));
  for (int k = 0; k < 3; ++k) p.push_back(arm.base_xyz[k]);
  for (int k = 0; k < 3; ++k) p.push_back(arm.base_rpy[k]);
  for (const DhJoint& j : arm.joints) p.insert(p.end(), {j.a, j.alpha, j.d, j.theta_offset});
  for (int k = 0; k < 3; ++k) p.push_back(arm.p_LastTool[k]);
  return p;
}

ArmModel ArmFromParams(const ArmModel& like, const double* p) {
  ArmModel arm = like;
  arm.base_xyz = {p[0], p[1], p[2]};
  arm.base_rpy = {p[3], p[4], p[5]};
  for (int i = 0; i < arm.NumJoints(); ++i) {
    const double* link = p + kArmBaseParams + kArmParamsPerJoint * i;
    arm.joints[i].a = link[0];
    arm.joints[i].alpha = link[1];
    arm.joints[i].d = link[2];
    arm.joints[i].theta_offset = link[3];
  }
  const double* tool = p + kArmBaseParams + kArmParamsPerJoint * arm.NumJoints();
  arm.p_LastTool = {tool[0], tool[1], tool[2]};
  return arm;
}

}  // namespace vgm
