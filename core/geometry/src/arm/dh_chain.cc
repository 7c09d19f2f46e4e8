#include "vgm/arm/dh_chain.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

#include "vgm/io/text.h"

namespace vgm {
namespace {

// Rz(theta) Tz(d) Tx(a) Rx(alpha), the standard DH link transform.
Eigen::Isometry3d LinkTransform(double theta, double d, double a, double alpha) {
  const double ct = std::cos(theta), st = std::sin(theta);
  const double ca = std::cos(alpha), sa = std::sin(alpha);
  Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
  x.linear() << ct, -st * ca, st * sa,  //
      st, ct * ca, -ct * sa,            //
      0, sa, ca;
  x.translation() << a * ct, a * st, d;
  return x;
}

// Radical-inverse (Halton) numbers: deterministic, well-spread restarts for the IK.
double RadicalInverse(int index, int base) {
  double result = 0;
  double f = 1.0 / base;
  for (int i = index; i > 0; i /= base) {
    result += f * (i % base);
    f /= base;
  }
  return result;
}

constexpr int kPrimes[kMaxJoints] = {2, 3, 5, 7, 11, 13, 17};
constexpr int kRestarts = 24;
constexpr double kReachTolerance = 1e-7;  // m: the accuracy IK promises
constexpr double kDampingSq = 1e-6;       // m^2: keeps the step bounded near singular poses
constexpr double kMaxStep = 0.5;          // rad per iteration, so Newton cannot jump branches
constexpr int kStallWindow = 20;          // iterations over which phase 1 must gain 10 %
constexpr double kPull = 0.5;             // gain of the null-space motion toward the reference
constexpr double kNullTolerance = 1e-8;   // rad: the reference pull has settled

}  // namespace

Eigen::Isometry3d ArmModel::X_RoverBase() const {
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(base_rpy[2], Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(base_rpy[1], Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(base_rpy[0], Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
  x.linear() = r;
  x.translation() = base_xyz;
  return x;
}

Status ArmModel::CheckLimits(const Eigen::VectorXd& q) const {
  if (q.size() != NumJoints()) {
    return InvalidInput("expected " + std::to_string(NumJoints()) + " joint angles, got " +
                        std::to_string(q.size()));
  }
  for (int i = 0; i < NumJoints(); ++i) {
    const DhJoint& j = joints[i];
    if (!std::isfinite(q[i])) {
      return InvalidInput("joint " + std::to_string(i + 1) + " (" + j.name + ") is not finite");
    }
    if (q[i] < j.min || q[i] > j.max) {
      return InvalidInput("joint " + std::to_string(i + 1) + " (" + j.name +
                          ") = " + FormatDouble(q[i]) + " rad is outside its limits [" +
                          FormatDouble(j.min) + ", " + FormatDouble(j.max) + "]");
    }
  }
  return Status::Ok();
}

DhChain::DhChain(ArmModel model) : model_(std::move(model)), X_RoverBase_(model_.X_RoverBase()) {
  VGM_CHECK(model_.NumJoints() >= kMinJoints && model_.NumJoints() <= kMaxJoints);
}

Eigen::Isometry3d DhChain::X_RoverLast(const Eigen::VectorXd& q) const {
  VGM_CHECK(q.size() == NumJoints());
  Eigen::Isometry3d x = X_RoverBase_;
  for (int i = 0; i < NumJoints(); ++i) {
    const DhJoint& j = model_.joints[i];
    x = x * LinkTransform(q[i] + j.theta_offset, j.d, j.a, j.alpha);
  }
  return x;
}

std::vector<Eigen::Vector3d> DhChain::SkeletonPoints(const Eigen::VectorXd& q) const {
  VGM_CHECK(q.size() == NumJoints());
  std::vector<Eigen::Vector3d> points;
  points.reserve(2 * size_t(NumJoints()) + 2);
  Eigen::Isometry3d x = X_RoverBase_;
  points.push_back(x.translation());
  for (int i = 0; i < NumJoints(); ++i) {
    const DhJoint& j = model_.joints[i];
    // The link's two legs: d along the previous z, then a along the new x.
    points.push_back(x * Eigen::Vector3d(0, 0, j.d));
    x = x * LinkTransform(q[i] + j.theta_offset, j.d, j.a, j.alpha);
    points.push_back(x.translation());
  }
  points.push_back(x * model_.p_LastTool);
  return points;
}

Eigen::Vector3d DhChain::ToolPosition(const Eigen::VectorXd& q) const {
  return X_RoverLast(q) * model_.p_LastTool;
}

Eigen::Matrix3Xd DhChain::ToolJacobian(const Eigen::VectorXd& q) const {
  Eigen::Vector3d p;
  return ToolJacobian(q, &p);
}

Eigen::Matrix3Xd DhChain::ToolJacobian(const Eigen::VectorXd& q, Eigen::Vector3d* p_Rover) const {
  VGM_CHECK(q.size() == NumJoints());
  const int n = NumJoints();
  // Joint i turns about z of frame i-1; collect those axes and origins, then the tool point.
  Eigen::Matrix3Xd axes(3, n);
  Eigen::Matrix3Xd origins(3, n);
  Eigen::Isometry3d x = X_RoverBase_;
  for (int i = 0; i < n; ++i) {
    axes.col(i) = x.linear().col(2);
    origins.col(i) = x.translation();
    const DhJoint& j = model_.joints[i];
    x = x * LinkTransform(q[i] + j.theta_offset, j.d, j.a, j.alpha);
  }
  *p_Rover = x * model_.p_LastTool;
  Eigen::Matrix3Xd jacobian(3, n);
  for (int i = 0; i < n; ++i) {
    jacobian.col(i) = axes.col(i).cross(*p_Rover - origins.col(i));
  }
  return jacobian;
}

Eigen::VectorXd DhChain::MidRange() const {
  Eigen::VectorXd q(NumJoints());
  for (int i = 0; i < NumJoints(); ++i) {
    q[i] = 0.5 * (model_.joints[i].min + model_.joints[i].max);
  }
  return q;
}

std::optional<IkSolution> DhChain::SolveFrom(const Eigen::Vector3d& p_Rover,
                                             const Eigen::VectorXd& q_start,
                                             const Eigen::VectorXd& q_reference,
                                             const IkOptions& options) const {
  const int n = NumJoints();
  Eigen::VectorXd q = q_start;
  std::optional<IkSolution> best;
  // Phase 1 (pull = 0) reaches the target by damped least squares from the start. Phase 2 keeps
  // it there while moving toward the reference within the null space of the Jacobian, and
  // stops when that motion vanishes: a pose on the solution set locally closest to q_reference.
  double pull = 0.0;
  double checkpoint_error = std::numeric_limits<double>::infinity();
  for (int it = 0; it < options.max_iterations; ++it) {
    Eigen::Vector3d p_now;
    const Eigen::Matrix3Xd full_jacobian = ToolJacobian(q, &p_now);
    const Eigen::Vector3d error = p_Rover - p_now;
    const double error_norm = error.norm();
    // A joint at a limit whose step would push it further out is held there this iteration.
    Eigen::VectorXd free = Eigen::VectorXd::Ones(n);
    Eigen::VectorXd dq, dq_null;
    for (int pass = 0; pass <= n; ++pass) {
      Eigen::Matrix3Xd jacobian = full_jacobian;
      for (int i = 0; i < n; ++i) jacobian.col(i) *= free[i];
      const Eigen::Matrix3d jjt = jacobian * jacobian.transpose();
      // The task step is damped (bounded near singular poses); the null-space projector is
      // not, or the pull toward the reference would leak into the task and never settle.
      const Eigen::LDLT<Eigen::Matrix3d> damped(jjt + kDampingSq * Eigen::Matrix3d::Identity());
      const Eigen::LDLT<Eigen::Matrix3d> exact(jjt + 1e-14 * Eigen::Matrix3d::Identity());
      const Eigen::VectorXd toward = (q_reference - q).cwiseProduct(free);
      dq_null = toward - jacobian.transpose() * exact.solve(jacobian * toward);
      dq = jacobian.transpose() * damped.solve(error) + pull * dq_null;
      bool changed = false;
      for (int i = 0; i < n; ++i) {
        const DhJoint& j = model_.joints[i];
        if (free[i] > 0 && ((q[i] <= j.min && dq[i] < 0) || (q[i] >= j.max && dq[i] > 0))) {
          free[i] = 0;
          changed = true;
        }
      }
      if (!changed) break;
    }
    if (error_norm < options.tolerance) {
      const double distance = (q - q_reference).norm();
      if (!best || distance < (best->q - q_reference).norm()) {
        best = IkSolution{q, error_norm, it};
      }
      if (pull > 0.0 && dq_null.norm() < kNullTolerance) break;
      pull = kPull;
    }
    if (best) best->iterations = it + 1;
    if (free.sum() < 3) break;  // too few joints left to place a point
    // Phase 1 stalled (a target out of reach, or a start caught at the limits): give up on this
    // start rather than spend every remaining iteration.
    if (!best && it % kStallWindow == kStallWindow - 1) {
      if (error_norm > 0.9 * checkpoint_error) break;
      checkpoint_error = error_norm;
    }
    const double step = dq.cwiseAbs().maxCoeff();
    if (step > kMaxStep) dq *= kMaxStep / step;
    q += dq;
    for (int i = 0; i < n; ++i) {
      q[i] = std::clamp(q[i], model_.joints[i].min, model_.joints[i].max);
    }
  }
  return best;
}

StatusOr<IkSolution> DhChain::SolvePosition(const Eigen::Vector3d& p_Rover,
                                            const Eigen::VectorXd& q_reference,
                                            const IkOptions& options) const {
  if (!p_Rover.allFinite()) return InvalidInput("IK target is not finite");
  VGM_RETURN_IF_ERROR(model_.CheckLimits(q_reference).WithContext("IK reference pose"));
  const int n = NumJoints();
  // First from the reference itself (its nearest solution); then deterministic restarts spread
  // over the joint ranges, keeping the solution closest to the reference.
  if (auto solution = SolveFrom(p_Rover, q_reference, q_reference, options)) return *solution;
  std::optional<IkSolution> best;
  for (int k = 1; k <= kRestarts; ++k) {
    Eigen::VectorXd start(n);
    for (int i = 0; i < n; ++i) {
      const DhJoint& j = model_.joints[i];
      start[i] = j.min + (j.max - j.min) * RadicalInverse(k, kPrimes[i]);
    }
    auto solution = SolveFrom(p_Rover, start, q_reference, options);
    if (solution &&
        (!best || (solution->q - q_reference).norm() < (best->q - q_reference).norm())) {
      best = solution;
    }
  }
  if (best) return *best;
  return NoSolution("target (" + FormatDouble(p_Rover.x()) + ", " + FormatDouble(p_Rover.y()) +
                    ", " + FormatDouble(p_Rover.z()) + ") is out of reach of arm '" + model_.name +
                    "' within its joint limits (to " + FormatDouble(kReachTolerance) + " m)");
}

StatusOr<Eigen::VectorXd> DhChain::SolveActualPosition(
    const Eigen::Vector3d& p_Rover, const Eigen::VectorXd& q_reference,
    const std::function<Eigen::Vector3d(const Eigen::VectorXd&)>& actual) const {
  Eigen::Vector3d aim = p_Rover;
  for (int iteration = 0; iteration < 10; ++iteration) {
    VGM_ASSIGN_OR_RETURN(const IkSolution solution, SolvePosition(aim, q_reference));
    const Eigen::Vector3d miss = p_Rover - actual(solution.q);
    if (miss.norm() < 1e-9) return solution.q;
    aim += miss;
  }
  return NoSolution("the arm's IK with its non-rigid effects did not settle within 1e-9 m");
}

}  // namespace vgm
