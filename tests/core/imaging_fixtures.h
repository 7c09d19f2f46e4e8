// Scenes for the imaging tests: an ideal pinhole camera looking along +x and plates in front of it.
#pragma once

#include <Eigen/Geometry>

#include "vgm/camera/camera_model.h"
#include "vgm/imaging/render.h"

namespace vgm::testing {

// CAHV, f = 600 px, 640 x 480, at the origin looking along rover +x (u along +y, v along +z).
inline CameraModel Pinhole(int width = 640, int height = 480, double f = 600) {
  CameraModel m;
  m.kind = CameraModelKind::kCahv;
  m.width = width;
  m.height = height;
  m.a = Eigen::Vector3d::UnitX();
  m.h = f * Eigen::Vector3d::UnitY() + 0.5 * (width - 1) * m.a;
  m.v = f * Eigen::Vector3d::UnitZ() + 0.5 * (height - 1) * m.a;
  return m;
}

// A plate at p facing back along `toward_camera` (unit), turned by `roll` about its normal and
// tilted by `tilt` about its own x axis.
inline Eigen::Isometry3d PlateFacing(const Eigen::Vector3d& p, const Eigen::Vector3d& toward_camera,
                                     double roll = 0, double tilt = 0) {
  const Eigen::Vector3d z = toward_camera.normalized();
  Eigen::Vector3d x = Eigen::Vector3d::UnitY() - z.y() * z;
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitZ() - z.z() * z;
  x.normalize();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
               Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()).toRotationMatrix();
  X.translation() = p;
  return X;
}

// Default conditions without sensor noise, in 16 bits.
inline RenderOptions NoiseFree() {
  RenderOptions o;
  o.bit_depth = 16;
  o.read_noise = 0;
  o.shot_noise = 0;
  return o;
}

}  // namespace vgm::testing
