// A serial arm of revolute joints in standard (distal) Denavit-Hartenberg form (docs/interfaces.md
// §3): link i maps frame i into frame i-1 by Rz(q_i + theta_offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i);
// frame 0 is the arm base, placed in the rover frame by X_RoverBase; the fiducial (tool point)
// is fixed in the last link frame. Frames, units and names: docs/conventions.md.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "vgm/common/status.h"

namespace vgm {

struct DhJoint {
  std::string name;
  double a = 0;             // m
  double alpha = 0;         // rad
  double d = 0;             // m
  double theta_offset = 0;  // rad
  double min = 0;           // joint limits (rad)
  double max = 0;
};

struct ArmModel {
  std::string name;
  Eigen::Vector3d base_xyz = Eigen::Vector3d::Zero();  // p_Rover of the base origin
  Eigen::Vector3d base_rpy = Eigen::Vector3d::Zero();  // roll, pitch, yaw: Rz(y) Ry(p) Rx(r)
  std::vector<DhJoint> joints;
  Eigen::Vector3d p_LastTool = Eigen::Vector3d::Zero();  // the fiducial in the last link frame
  std::optional<Eigen::Vector3d> tool_normal;            // unit, last link frame

  int NumJoints() const { return static_cast<int>(joints.size()); }
  Eigen::Isometry3d X_RoverBase() const;
  // Whether q lies within every joint's [min, max]; if not, says which joint and by how much.
  Status CheckLimits(const Eigen::VectorXd& q) const;
};

inline constexpr int kMinJoints = 4;
inline constexpr int kMaxJoints = 7;

// Joint angles from inverse kinematics, and how well they reach the target.
struct IkSolution {
  Eigen::VectorXd q;
  double position_error = 0;  // ||ToolPosition(q) - target|| (m)
  int iterations = 0;
};

struct IkOptions {
  double tolerance = 1e-9;  // m; the solution is reported out of reach above 1e-7 m
  int max_iterations = 200;
};

class DhChain {
 public:
  explicit DhChain(ArmModel model);

  const ArmModel& model() const { return model_; }
  int NumJoints() const { return model_.NumJoints(); }

  // Pose of the last link frame in the rover frame.
  Eigen::Isometry3d X_RoverLast(const Eigen::VectorXd& q) const;
  // The arm as a polyline in the rover frame, from the base origin through each link's two legs
  // (d along the joint axis, then a) to the tool point: what fault protection keeps out of
  // keep-out volumes.
  std::vector<Eigen::Vector3d> SkeletonPoints(const Eigen::VectorXd& q) const;
  // The fiducial's position in the rover frame (forward kinematics, T3).
  Eigen::Vector3d ToolPosition(const Eigen::VectorXd& q) const;
  // d ToolPosition / dq (3 x N), exact (geometric Jacobian of revolute joints).
  Eigen::Matrix3Xd ToolJacobian(const Eigen::VectorXd& q) const;
  // Both at once (one pass over the links).
  Eigen::Matrix3Xd ToolJacobian(const Eigen::VectorXd& q, Eigen::Vector3d* p_Rover) const;

  // Joint angles within the limits that put the tool point at p_Rover, the one closest to
  // q_reference that the iteration reaches: deterministic for given inputs. kNoSolution ("out of
  // reach") when no start converges to within 1e-7 m; kInvalidInput for a malformed reference.
  StatusOr<IkSolution> SolvePosition(const Eigen::Vector3d& p_Rover,
                                     const Eigen::VectorXd& q_reference,
                                     const IkOptions& options = {}) const;

  // IK for an arm whose fiducial lands at actual(q) rather than at ToolPosition(q), by small,
  // smooth effects no DH table holds (droop, backlash): solve this rigid chain, then re-aim by
  // the miss until actual(q) is within 1e-9 m; kNoSolution if it does not settle.
  StatusOr<Eigen::VectorXd> SolveActualPosition(
      const Eigen::Vector3d& p_Rover, const Eigen::VectorXd& q_reference,
      const std::function<Eigen::Vector3d(const Eigen::VectorXd&)>& actual) const;

  // The default reference pose: the middle of each joint's range.
  Eigen::VectorXd MidRange() const;

 private:
  std::optional<IkSolution> SolveFrom(const Eigen::Vector3d& p_Rover,
                                      const Eigen::VectorXd& q_start,
                                      const Eigen::VectorXd& q_reference,
                                      const IkOptions& options) const;

  ArmModel model_;
  Eigen::Isometry3d X_RoverBase_;
};

// Reads arm.json (docs/interfaces.md §3); errors name the file and the field.
StatusOr<ArmModel> ParseArmModel(const std::string& text, const std::string& source);
StatusOr<ArmModel> ReadArmModel(const std::string& path);
std::string FormatArmModel(const ArmModel& model);

}  // namespace vgm
