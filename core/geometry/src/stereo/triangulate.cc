#include "vgm/stereo/triangulate.h"

#include <cmath>

#include "camera/jet_scalar.h"
#include "vgm/camera/projection.h"
#include "vgm/io/text.h"

namespace vgm {
namespace {

constexpr double kMinRayAngle = 1e-6;  // rad; below this the depth is not determined

// Closest approach of the rays o1 + s d1 and o2 + t d2 (unit directions).
template <typename T>
struct Approach {
  T s, t;
  T midpoint[3];
  T gap;
};

template <typename T>
bool ClosestApproach(const T* o1, const T* d1, const T* o2, const T* d2, Approach<T>* out) {
  using internal::Dot3;
  using std::sqrt;
  const T w[3] = {o1[0] - o2[0], o1[1] - o2[1], o1[2] - o2[2]};
  const T b = Dot3(d1, d2);
  const T d = Dot3(d1, w);
  const T e = Dot3(d2, w);
  const T denom = T(1.0) - b * b;  // sin^2 of the angle between the rays
  if (!(ValueOf(denom) > kMinRayAngle * kMinRayAngle)) return false;
  out->s = (b * e - d) / denom;
  out->t = (e - b * d) / denom;
  T gap_sq = T(0.0);
  for (int k = 0; k < 3; ++k) {
    const T p1 = o1[k] + out->s * d1[k];
    const T p2 = o2[k] + out->t * d2[k];
    out->midpoint[k] = T(0.5) * (p1 + p2);
    gap_sq += (p1 - p2) * (p1 - p2);
  }
  out->gap = sqrt(gap_sq + T(1e-300));
  return true;
}

}  // namespace

StatusOr<StereoPoint> Triangulate(const CameraModel& left, const CameraModel& right,
                                  const Eigen::Vector2d& uv_left, const Eigen::Vector2d& uv_right,
                                  double sigma_px) {
  if (!(sigma_px >= 0.0) || !std::isfinite(sigma_px)) {
    return InvalidInput("sigma_px must be finite and >= 0, got " + FormatDouble(sigma_px));
  }
  // Rays and their pixel derivatives, then the midpoint differentiated through them.
  VGM_ASSIGN_OR_RETURN(const RayJacobians ray_left, PixelToRayWithJacobians(left, uv_left));
  VGM_ASSIGN_OR_RETURN(const RayJacobians ray_right, PixelToRayWithJacobians(right, uv_right));

  using Jet = ceres::Jet<double, 4>;
  Jet o1[3], d1[3], o2[3], d2[3];
  for (int k = 0; k < 3; ++k) {
    o1[k] = Jet(ray_left.ray.origin_Rover[k]);
    d1[k] = Jet(ray_left.ray.direction_Rover[k]);
    o2[k] = Jet(ray_right.ray.origin_Rover[k]);
    d2[k] = Jet(ray_right.ray.direction_Rover[k]);
    for (int j = 0; j < 2; ++j) {
      o1[k].v[j] = ray_left.dorigin_duv(k, j);
      d1[k].v[j] = ray_left.ddirection_duv(k, j);
      o2[k].v[2 + j] = ray_right.dorigin_duv(k, j);
      d2[k].v[2 + j] = ray_right.ddirection_duv(k, j);
    }
  }
  Approach<Jet> approach;
  if (!ClosestApproach(o1, d1, o2, d2, &approach)) {
    return NoSolution("the left and right rays are parallel (less than 1e-6 rad apart)");
  }
  if (!(approach.s.a > 0.0) || !(approach.t.a > 0.0)) {
    return NoSolution(std::string("the rays meet behind the ") +
                      (approach.s.a > 0.0 ? "right" : "left") + " camera");
  }
  StereoPoint out;
  Eigen::Matrix<double, 3, 4> dp_duv;
  for (int k = 0; k < 3; ++k) {
    out.p_Rover[k] = approach.midpoint[k].a;
    dp_duv.row(k) = approach.midpoint[k].v.transpose();
  }
  out.covariance = sigma_px * sigma_px * dp_duv * dp_duv.transpose();
  out.miss_distance = approach.gap.a;
  out.range_left = approach.s.a;
  out.range_right = approach.t.a;
  return out;
}

}  // namespace vgm
