// The daemon's own fault protection: checked before any Modbus write, whatever the ground says.
// A path is the straight line in joint space between consecutive waypoints (how a §7 controller
// moves: every joint arrives together), checked at every step of path_resolution_rad.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "vgm/arm/dh_chain.h"
#include "vgm/common/status.h"

namespace vgm {

// An axis-aligned box in the rover frame the arm must never enter.
struct KeepOutBox {
  std::string name;
  Eigen::Vector3d min_Rover = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_Rover = Eigen::Vector3d::Zero();
};

struct FaultProtectionOptions {
  double max_joint_step_rad = 1.0;    // largest change of any joint between two waypoints
  double path_resolution_rad = 0.01;  // joint-space spacing of the checked samples
  double segment_spacing_m = 0.02;    // spacing of checked points along each arm segment
  double link_radius_m = 0.03;        // the arm's thickness: boxes and ground grow by this much
  bool has_ground = false;
  double ground_z_Rover = 0;  // the ground plane (z is down): the arm stays at smaller z
  std::vector<KeepOutBox> keep_out;
};

class FaultProtection {
 public:
  FaultProtection(DhChain chain, FaultProtectionOptions options);

  const FaultProtectionOptions& options() const { return options_; }

  // Joint limits at every waypoint, the step between consecutive ones, and the whole arm
  // (SkeletonPoints, sampled) outside every keep-out volume along each interpolated segment.
  // kInvalidInput saying which pose, joint, volume and by how much. q_start is where the arm
  // is: only its keep-out clearance is checked (encoders may read a hair past a limit).
  Status CheckPath(const Eigen::VectorXd& q_start, const std::vector<Eigen::VectorXd>& poses) const;

 private:
  Status CheckPose(const Eigen::VectorXd& q, const std::string& where) const;

  DhChain chain_;
  FaultProtectionOptions options_;
};

}  // namespace vgm
