// Conversion between JPL CAHV/CAHVOR/CAHVORE models and mrcal's intrinsics + extrinsics.
//
// mrcal describes a camera by a lens model in the camera frame (x right, y down, z forward)
// plus the pose of that frame. For a CAHV-family model the camera frame has axes H', V', A
// (cmod_cahv_internal's unit image axes) and origin C, and
//   intrinsics = fx fy cx cy [alpha beta r0 r1 r2 [e0 e1 e2]]
// with fx = Hs, cx = Hc, fy = Vs, cy = Vc and O = R_RoverCam (sin a cos b, sin b, cos a cos b).
// This is how mrcal's own cahvor.py reads and writes .cahvor files.
//
// Frames, units, pixel convention and names: docs/conventions.md.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "vgm/camera/camera_model.h"
#include "vgm/common/status.h"

namespace vgm {

struct MrcalCamera {
  std::string lensmodel;  // LENSMODEL_PINHOLE, LENSMODEL_CAHVOR, LENSMODEL_CAHVORE_linearity=L
  std::vector<double> intrinsics;
  Eigen::Matrix3d R_RoverCam = Eigen::Matrix3d::Identity();  // mrcal's Rt_ref_cam rotation
  Eigen::Vector3d p_RoverCam = Eigen::Vector3d::Zero();      // and translation (= C)
  int width = 0;
  int height = 0;
};

// Fails when the model has skew (H' not perpendicular to V' to 1e-9 rad) or a left-handed
// image: mrcal's pinhole core cannot hold either. A CAHVOR with R = 0 maps to a pinhole.
StatusOr<MrcalCamera> ToMrcal(const CameraModel& model);
StatusOr<CameraModel> FromMrcal(const MrcalCamera& camera);

}  // namespace vgm
