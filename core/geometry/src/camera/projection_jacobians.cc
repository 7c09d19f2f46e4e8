// Automatic derivatives of the projection templates. Kept in its own translation unit because
// ceres::Jet instantiations are slow to compile.
#include "camera/jet_scalar.h"
#include "vgm/camera/projection.h"

namespace vgm {

StatusOr<ProjectionJacobians> ProjectWithJacobians(const CameraModel& model,
                                                   const Eigen::Vector3d& p_Rover) {
  constexpr int kN = 3 + kMaxCameraParams;
  using Jet = ceres::Jet<double, kN>;
  double params[kMaxCameraParams];
  model.ToParams(params);
  Jet m[kMaxCameraParams];
  for (int i = 0; i < kMaxCameraParams; ++i) m[i] = Jet(params[i], 3 + i);
  Jet p[3];
  for (int i = 0; i < 3; ++i) p[i] = Jet(p_Rover[i], i);
  Jet uv[2];
  const CameraResult result = ProjectToPixel(model.kind, m, p, uv);
  if (result != CameraResult::kOk) {
    return ProjectToPixel(model, p_Rover).status();  // the same failure, with its message
  }
  ProjectionJacobians out;
  const int n = model.NumParams();
  out.duv_dparams.resize(2, n);
  for (int row = 0; row < 2; ++row) {
    out.uv[row] = uv[row].a;
    for (int k = 0; k < 3; ++k) out.duv_dp(row, k) = uv[row].v[k];
    for (int k = 0; k < n; ++k) out.duv_dparams(row, k) = uv[row].v[3 + k];
  }
  return out;
}

StatusOr<RayJacobians> PixelToRayWithJacobians(const CameraModel& model,
                                               const Eigen::Vector2d& uv) {
  using Jet = ceres::Jet<double, 2>;
  double params[kMaxCameraParams];
  model.ToParams(params);
  Jet m[kMaxCameraParams];
  for (int i = 0; i < kMaxCameraParams; ++i) m[i] = Jet(params[i]);
  const Jet uv_jet[2] = {Jet(uv.x(), 0), Jet(uv.y(), 1)};
  Jet origin[3];
  Jet direction[3];
  const CameraResult result = PixelToRay(model.kind, m, uv_jet, origin, direction);
  if (result != CameraResult::kOk) return PixelToRay(model, uv).status();
  RayJacobians out;
  for (int k = 0; k < 3; ++k) {
    out.ray.origin_Rover[k] = origin[k].a;
    out.ray.direction_Rover[k] = direction[k].a;
    out.dorigin_duv.row(k) = origin[k].v.transpose();
    out.ddirection_duv.row(k) = direction[k].v.transpose();
  }
  return out;
}

}  // namespace vgm
