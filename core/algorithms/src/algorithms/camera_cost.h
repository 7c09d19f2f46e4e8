// The cost the camera refits share: a point imaged by one camera model, every parameter block
// (C A H V O R E) free.
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <vector>

#include "camera/jet_scalar.h"
#include "vgm/arm/dh_chain.h"
#include "vgm/camera/projection.h"
#include "vgm/io/dataset.h"

namespace vgm::internal {

inline constexpr int kBlocks = 7;  // C A H V O R E, three values each

// The fiducial at p_Rover (nominal forward kinematics) must image at its detected pixel.
struct HipsReprojection {
  HipsReprojection(CameraModelKind kind, double linearity, const Eigen::Vector3d& p_Rover,
                   const Eigen::Vector2d& uv, double sigma_px)
      : kind_(kind), linearity_(linearity), p_Rover_(p_Rover), uv_(uv), sigma_px_(sigma_px) {}

  template <typename T>
  bool operator()(const T* c, const T* a, const T* h, const T* v, const T* o, const T* r,
                  const T* e, T* residual) const {
    T m[kMaxCameraParams];
    const T* blocks[kBlocks] = {c, a, h, v, o, r, e};
    for (int b = 0; b < kBlocks; ++b) {
      for (int k = 0; k < 3; ++k) m[3 * b + k] = blocks[b][k];
    }
    m[kParamLinearity] = T(linearity_);
    const T p[3] = {T(p_Rover_.x()), T(p_Rover_.y()), T(p_Rover_.z())};
    T uv[2];
    if (ProjectToPixel(kind_, m, p, uv) != CameraResult::kOk) return false;
    residual[0] = (uv[0] - uv_.x()) / sigma_px_;
    residual[1] = (uv[1] - uv_.y()) / sigma_px_;
    return true;
  }

  static ceres::CostFunction* Create(CameraModelKind kind, double linearity,
                                     const Eigen::Vector3d& p_Rover, const Eigen::Vector2d& uv,
                                     double sigma_px) {
    return new ceres::AutoDiffCostFunction<HipsReprojection, 2, 3, 3, 3, 3, 3, 3, 3>(
        new HipsReprojection(kind, linearity, p_Rover, uv, sigma_px));
  }

  CameraModelKind kind_;
  double linearity_;
  Eigen::Vector3d p_Rover_;
  Eigen::Vector2d uv_;
  double sigma_px_;
};

// What the camera refits fit: where the nominal arm puts the fiducial at each sample's joints,
// and the pixels it was seen at.
struct CameraSamples {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> left_px, right_px;
};
inline CameraSamples NominalFiducialPixels(const NominalSystem& nominal,
                                           const std::vector<Sample>& train) {
  const DhChain chain(nominal.arm);
  CameraSamples out;
  for (const Sample& s : train) {
    out.points.push_back(chain.ToolPosition(s.q));
    out.left_px.push_back(s.uv_left);
    out.right_px.push_back(s.uv_right);
  }
  return out;
}

// The camera's used parameter blocks: C A H V, and O R for CAHVOR, and E for CAHVORE.
inline int UsedCameraBlocks(CameraModelKind kind) {
  return kind == CameraModelKind::kCahv ? 4 : kind == CameraModelKind::kCahvor ? 6 : 7;
}

}  // namespace vgm::internal
