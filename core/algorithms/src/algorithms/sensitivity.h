// First-order sensitivities for the predicted residuals: central differences of a 3-vector
// function of a parameter vector. Shared by HIPS, DHTune and joint.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <vector>

#include "vgm/camera/camera_model.h"
#include "vgm/stereo/triangulate.h"

namespace vgm::internal {

using PointFunction = std::function<std::optional<Eigen::Vector3d>(const std::vector<double>&)>;

// d f / d x (3 x x.size()), relative step 1e-6; nothing if f fails at a step.
inline std::optional<Eigen::MatrixXd> CentralDifferences(const std::vector<double>& x,
                                                         const PointFunction& f) {
  Eigen::MatrixXd jacobian(3, static_cast<Eigen::Index>(x.size()));
  for (size_t k = 0; k < x.size(); ++k) {
    const double step = 1e-6 * std::max(1.0, std::abs(x[k]));
    std::vector<double> plus = x, minus = x;
    plus[k] += step;
    minus[k] -= step;
    const auto a = f(plus);
    const auto b = f(minus);
    if (!a || !b) return std::nullopt;
    jacobian.col(static_cast<Eigen::Index>(k)) = (*a - *b) / (2 * step);
  }
  return jacobian;
}

// d p / d (the first `count` parameters of one camera) for the point triangulated from uv.
inline std::optional<Eigen::MatrixXd> TriangulationJacobian(const CameraModel& left,
                                                            const CameraModel& right, bool of_left,
                                                            int count,
                                                            const Eigen::Vector2d& uv_left,
                                                            const Eigen::Vector2d& uv_right) {
  const CameraModel& camera = of_left ? left : right;
  double params[kMaxCameraParams];
  camera.ToParams(params);
  const std::vector<double> x(params, params + count);
  return CentralDifferences(
      x, [&](const std::vector<double>& moved) -> std::optional<Eigen::Vector3d> {
        double all[kMaxCameraParams];
        std::copy(params, params + kMaxCameraParams, all);
        std::copy(moved.begin(), moved.end(), all);
        CameraModel perturbed = camera;
        perturbed.SetParams(all);
        auto point = of_left ? Triangulate(perturbed, right, uv_left, uv_right, 0.0)
                             : Triangulate(left, perturbed, uv_left, uv_right, 0.0);
        if (!point.ok()) return std::nullopt;
        return point->p_Rover;
      });
}

}  // namespace vgm::internal
