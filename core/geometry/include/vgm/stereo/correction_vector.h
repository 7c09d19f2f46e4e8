// The paper's correction vector (Section 2.2): where the arm's nominal kinematics put the
// fiducial (P_kin, T3) less where the nominal cameras see it (P_vis, T1), anchored at P_vis.
// EPEC tabulates them; the ground server stores one per observed pose.
//
// Frames, units, pixel convention and names: docs/conventions.md.
#pragma once

#include <Eigen/Core>

#include "vgm/io/dataset.h"
#include "vgm/common/status.h"

namespace vgm {

struct CorrectionVector {
  Eigen::Vector3d p_vis_Rover = Eigen::Vector3d::Zero();  // triangulated by the nominal cameras
  Eigen::Vector3d cv_Rover = Eigen::Vector3d::Zero();     // P_kin - P_vis (m)
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();   // of cv from detection noise (m^2)
};

// The vector at one pose: `p_kin_Rover` is the nominal arm's tool position at the reported
// joints, the pixels the fiducial's detections, `sigma_px` their 1-sigma noise. Fails (as
// Triangulate does) when the rays do not meet in front of both cameras.
StatusOr<CorrectionVector> MeasureCorrectionVector(const NominalSystem& nominal,
                                                   const Eigen::Vector3d& p_kin_Rover,
                                                   const Eigen::Vector2d& uv_left,
                                                   const Eigen::Vector2d& uv_right,
                                                   double sigma_px);

}  // namespace vgm
