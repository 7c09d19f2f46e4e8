#include "vgm/camera/projection.h"

#include <cstdio>

namespace vgm {

const char* CameraResultMessage(CameraResult result) {
  switch (result) {
    case CameraResult::kOk:
      return "ok";
    case CameraResult::kBehindCamera:
      return "behind the camera";
    case CameraResult::kOutsideDomain:
      return "outside the camera model's field of view";
    case CameraResult::kNoConvergence:
      return "the camera model's iteration did not converge (too close to the camera?)";
  }
  return "unknown camera result";
}

namespace {

std::string FormatPoint(const double* p, int n) {
  std::string out = "(";
  char buffer[32];
  for (int i = 0; i < n; ++i) {
    std::snprintf(buffer, sizeof(buffer), "%s%.9g", i ? ", " : "", p[i]);
    out += buffer;
  }
  return out + ")";
}

}  // namespace

StatusOr<Eigen::Vector2d> ProjectToPixel(const CameraModel& model, const Eigen::Vector3d& p_Rover) {
  double params[kMaxCameraParams];
  model.ToParams(params);
  Eigen::Vector2d uv;
  const CameraResult result = ProjectToPixel(model.kind, params, p_Rover.data(), uv.data());
  if (result != CameraResult::kOk) {
    return NoSolution("point " + FormatPoint(p_Rover.data(), 3) +
                      " cannot be projected: " + CameraResultMessage(result));
  }
  return uv;
}

int ProjectToPixels(const CameraModel& model, const Eigen::Matrix3Xd& p_Rover, Eigen::Matrix2Xd* uv,
                    std::vector<CameraResult>* results) {
  double params[kMaxCameraParams];
  model.ToParams(params);
  const Eigen::Index n = p_Rover.cols();
  uv->resize(2, n);
  results->resize(static_cast<size_t>(n));
  int failures = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const CameraResult result =
        ProjectToPixel(model.kind, params, p_Rover.col(i).data(), uv->col(i).data());
    (*results)[static_cast<size_t>(i)] = result;
    failures += result != CameraResult::kOk;
  }
  return failures;
}

StatusOr<Ray> PixelToRay(const CameraModel& model, const Eigen::Vector2d& uv) {
  double params[kMaxCameraParams];
  model.ToParams(params);
  Ray ray;
  const CameraResult result = PixelToRay(model.kind, params, uv.data(), ray.origin_Rover.data(),
                                         ray.direction_Rover.data());
  if (result != CameraResult::kOk) {
    return NoSolution("pixel " + FormatPoint(uv.data(), 2) +
                      " has no ray: " + CameraResultMessage(result));
  }
  return ray;
}

}  // namespace vgm
