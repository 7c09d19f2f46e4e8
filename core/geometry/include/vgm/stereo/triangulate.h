// The flight standard's T1: the rover-frame point seen at a left/right pixel pair.
//
// Frames, units, pixel convention and names: docs/conventions.md.
#pragma once

#include <Eigen/Core>

#include "vgm/camera/camera_model.h"
#include "vgm/common/status.h"

namespace vgm {

struct StereoPoint {
  Eigen::Vector3d p_Rover;
  // First-order covariance of p_Rover (m^2) from independent pixel noise of sigma_px on each of
  // ul, vl, ur, vr.
  Eigen::Matrix3d covariance;
  // Distance between the two rays at their closest approach (m): a consistency check.
  double miss_distance = 0;
  // Distances from each ray's origin to the point, along the ray (m).
  double range_left = 0;
  double range_right = 0;
};

// The midpoint of the rays' closest approach (the rays' origins move with the pupil for
// CAHVORE). Fails with kNoSolution when the rays are parallel (less than 1e-6 rad apart) or meet
// behind either camera.
StatusOr<StereoPoint> Triangulate(const CameraModel& left, const CameraModel& right,
                                  const Eigen::Vector2d& uv_left, const Eigen::Vector2d& uv_right,
                                  double sigma_px);

}  // namespace vgm
