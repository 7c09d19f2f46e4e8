// Where a proposal expects the cameras to see the fiducial after the move, and how sure it is:
// a workspace point with its 1-sigma covariance, projected into both images with the covariance
// carried to first order (duv_dp C duv_dp^T). What the review client draws as a dot and an
// ellipse per proposal.
//
// Frames, units, pixel convention and names: docs/conventions.md.
#pragma once

#include <Eigen/Core>

#include "vgm/camera/camera_model.h"
#include "vgm/common/status.h"

namespace vgm {

struct ImagePrediction {
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  Eigen::Matrix2d covariance_px2 = Eigen::Matrix2d::Zero();
};

struct PredictedFiducial {
  Eigen::Vector3d p_Rover = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance_m2 = Eigen::Matrix3d::Zero();  // rover frame
  ImagePrediction left, right;
};

// kNoSolution when the point does not project into a camera (behind it, say).
StatusOr<PredictedFiducial> PredictFiducial(const CameraModel& left, const CameraModel& right,
                                            const Eigen::Vector3d& p_Rover,
                                            const Eigen::Matrix3d& covariance_m2);

// The 1-sigma ellipse of a 2x2 covariance: semi-axes (major first, px) and the major axis's
// angle from +u toward +v (rad).
struct Ellipse {
  double major_px = 0, minor_px = 0, angle = 0;
};
Ellipse EllipseOf(const Eigen::Matrix2d& covariance_px2);

}  // namespace vgm
