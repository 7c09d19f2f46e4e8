// Camera models for the tests: the testbed's nominal hazcam, and the Vision Workbench's real
// fisheye CAHVORE (visionworkbench, src/vw/Camera/tests/TestCAHVOREModel.cxx) in each type.
#pragma once

#include "vgm/camera/camera_model.h"
#include "vgm/camera/model_io.h"

#ifndef VGM_SOURCE_DIR
#error "VGM_SOURCE_DIR must be defined by the build"
#endif

namespace vgm::testing {

inline std::string SourcePath(const std::string& relative) {
  return std::string(VGM_SOURCE_DIR) + "/" + relative;
}

inline CameraModel TestbedLeft() {
  return ReadCameraModel(SourcePath("data/testbed/left.cahvore")).value();
}
inline CameraModel TestbedRight() {
  return ReadCameraModel(SourcePath("data/testbed/right.cahvore")).value();
}

// The Vision Workbench fisheye: type 3, linearity 0.37, non-zero E, 1024 x 1024.
inline CameraModel VwFisheye(CahvoreType type = CahvoreType::kGeneral) {
  CameraModel m;
  m.kind = CameraModelKind::kCahvore;
  m.cahvore_type = type;
  m.linearity = type == CahvoreType::kGeneral ? 0.37 : (type == CahvoreType::kPerspective ? 1 : 0);
  m.width = 1024;
  m.height = 1024;
  m.c = {0.606185, -0.043367, -0.234891};
  m.a = Eigen::Vector3d(0.712013, 0.037316, 0.701174).normalized();
  m.h = {353.341, 474.873, 350.82};
  m.v = {44.0102, 16.904, 683.916};
  m.o = Eigen::Vector3d(0.712953, 0.038186, 0.700171).normalized();
  m.r = {3e-06, -0.013032, -0.00754};
  m.e = {0.000942, 0.00228, 0.001613};
  return m;
}

// The testbed camera as CAHVOR (the same C, A, H, V, O, R) and as CAHV.
inline CameraModel TestbedCahvor() {
  CameraModel m = TestbedLeft();
  m.kind = CameraModelKind::kCahvor;
  m.r = {0.0, -0.03, 0.01};
  return m;
}
inline CameraModel TestbedCahv() {
  CameraModel m = TestbedLeft();
  m.kind = CameraModelKind::kCahv;
  m.o = m.a;
  m.r.setZero();
  m.e.setZero();
  return m;
}

}  // namespace vgm::testing
