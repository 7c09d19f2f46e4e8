#include "vgm/imaging/fiducial.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace vgm {
namespace {
constexpr double kLimitMargin = 0.05;  // rad
}  // namespace

Eigen::Isometry3d PlateInLastLink(const ArmModel& arm) {
  Eigen::Vector3d n = arm.tool_normal ? *arm.tool_normal : arm.p_LastTool;
  VGM_CHECK(n.norm() >
            0);  // the arm reader refuses a tool at the last link origin without a normal
  n.normalize();
  Eigen::Vector3d x = Eigen::Vector3d::UnitY() - n.y() * n;
  if (x.norm() < 1e-9) x = Eigen::Vector3d::UnitZ() - n.z() * n;  // n along y: any x will do
  x.normalize();
  Eigen::Isometry3d X_LastPlate = Eigen::Isometry3d::Identity();
  X_LastPlate.linear().col(0) = x;
  X_LastPlate.linear().col(1) = n.cross(x);
  X_LastPlate.linear().col(2) = n;
  X_LastPlate.translation() = arm.p_LastTool;
  return X_LastPlate;
}

Eigen::Isometry3d PlatePose(const DhChain& chain, const Eigen::VectorXd& q) {
  return chain.X_RoverLast(q) * PlateInLastLink(chain.model());
}

StatusOr<Eigen::VectorXd> SolvePresenting(const DhChain& chain, const Eigen::Vector3d& p_Rover,
                                          const Eigen::Vector3d& toward_Rover,
                                          const Eigen::VectorXd& q_reference) {
  auto start = chain.SolvePosition(p_Rover, q_reference);
  if (!start.ok()) return start.status();
  Eigen::VectorXd q = start.value().q;
  const Eigen::Vector3d u = (toward_Rover - p_Rover).normalized();
  const int n = chain.NumJoints();
  auto normal = [&](const Eigen::VectorXd& x) {
    return PlatePose(chain, x).linear().col(2).eval();
  };
  double misalignment = (normal(q) - u).norm();
  double step_limit = 0.5;
  for (int iteration = 0; iteration < 60 && misalignment > 1e-9 && step_limit > 1e-6; ++iteration) {
    const Eigen::Vector3d nq = normal(q);
    Eigen::Matrix3Xd dn_dq(3, n);
    for (int j = 0; j < n; ++j) {
      Eigen::VectorXd h = Eigen::VectorXd::Zero(n);
      h[j] = 1e-6;
      dn_dq.col(j) = (normal(q + h) - normal(q - h)) / 2e-6;
    }
    const Eigen::Matrix3Xd dp_dq = chain.ToolJacobian(q);
    const Eigen::MatrixXd null_space =
        Eigen::MatrixXd::Identity(n, n) -
        dp_dq.completeOrthogonalDecomposition().pseudoInverse() * dp_dq;
    const Eigen::MatrixXd a = dn_dq * null_space;
    const Eigen::Matrix3d damped = a * a.transpose() + 1e-6 * Eigen::Matrix3d::Identity();
    Eigen::VectorXd dq = null_space * a.transpose() * damped.ldlt().solve(u - nq);
    if (dq.norm() > step_limit) dq *= step_limit / dq.norm();
    Eigen::VectorXd stepped = q + dq;
    for (int j = 0; j < n; ++j) {
      // Keep clear of the limits: a pose commanded at a limit is left by the smallest error.
      const DhJoint& joint = chain.model().joints[j];
      const double margin = std::min(kLimitMargin, 0.05 * (joint.max - joint.min));
      stepped[j] = std::clamp(stepped[j], joint.min + margin, joint.max - margin);
    }
    auto next = chain.SolvePosition(p_Rover, stepped);
    bool clear = next.ok();
    for (int j = 0; j < n && clear; ++j) {
      const DhJoint& joint = chain.model().joints[j];
      const double margin = std::min(kLimitMargin, 0.05 * (joint.max - joint.min));
      const double qj = next.value().q[j];
      clear = qj >= joint.min + margin && qj <= joint.max - margin;
    }
    const double next_misalignment = clear ? (normal(next.value().q) - u).norm() : 1e300;
    if (next_misalignment < misalignment - 1e-12) {
      q = next.value().q;
      misalignment = next_misalignment;
    } else {
      step_limit *= 0.3;  // the limits or the curvature: a shorter step
    }
  }
  return q;
}

}  // namespace vgm
