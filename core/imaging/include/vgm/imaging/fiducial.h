// The fiducial plate (docs/interfaces.md §6): a 40 mm square 2x2 checker centred on the tool point,
// black where the plate's own x and y have the same sign. Its normal n is tool.normal when the
// arm model gives one, else the direction from the last link origin to the tool point; its x
// axis is the last link's y axis made orthogonal to n.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "vgm/arm/dh_chain.h"

namespace vgm {

inline constexpr double kFiducialSide = 0.040;  // m

// X_LastPlate: the plate frame (origin at the tool point, z = n) in the last link frame.
Eigen::Isometry3d PlateInLastLink(const ArmModel& arm);
// X_RoverPlate for joint angles q of the given chain.
Eigen::Isometry3d PlatePose(const DhChain& chain, const Eigen::VectorXd& q);

// Joint angles that put the plate centre at p_Rover (exactly, as DhChain::SolvePosition) with
// the printed face turned as far toward toward_Rover (e.g. the cameras) as the remaining degrees
// of freedom and the joint limits allow: the plate normal is rotated in the null space of the
// position task by damped Gauss-Newton steps, each followed by the position IK from the stepped
// pose, which is kept 0.05 rad (or 5 % of the range) inside the joint limits. kNoSolution when
// the position is out of reach.
StatusOr<Eigen::VectorXd> SolvePresenting(const DhChain& chain, const Eigen::Vector3d& p_Rover,
                                          const Eigen::Vector3d& toward_Rover,
                                          const Eigen::VectorXd& q_reference);

// Which part of the pattern the plate point (x, y) lies on.
enum class PlateRegion { kOff, kBlack, kWhite };
inline PlateRegion PlateRegionAt(double x, double y, double side = kFiducialSide) {
  const double h = 0.5 * side;
  if (!(x > -h && x < h && y > -h && y < h)) return PlateRegion::kOff;
  return (x > 0) == (y > 0) ? PlateRegion::kBlack : PlateRegion::kWhite;
}

}  // namespace vgm
