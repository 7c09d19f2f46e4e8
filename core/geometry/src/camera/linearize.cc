#include "vgm/camera/linearize.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "vgm/camera/projection.h"

namespace vgm {

StatusOr<CameraModel> LinearizeToCahv(const CameraModel& model, const LinearizeOptions& options) {
  const int out_w = options.width > 0 ? options.width : model.width;
  const int out_h = options.height > 0 ? options.height : model.height;
  if (model.width <= 0 || model.height <= 0 || out_w <= 0 || out_h <= 0) {
    return InvalidInput("linearize: image sizes must be positive");
  }
  const double last_u = model.width - 1, last_v = model.height - 1;
  // The new axis looks through the centre of the original image.
  VGM_ASSIGN_OR_RETURN(const Ray centre, PixelToRay(model, {last_u / 2.0, last_v / 2.0}));
  const Eigen::Vector3d a = centre.direction_Rover;
  // Right and down from the original model, made orthogonal to the new axis.
  const Eigen::Vector3d down0 = model.a.cross(model.h);
  const Eigen::Vector3d right = down0.normalized().cross(a).normalized();
  const Eigen::Vector3d down = a.cross(right).normalized();

  // The edges' directions, projected onto the horizontal and vertical planes through A. The
  // middle rows and columns use whole pixels, as cmod does.
  const double mid_u = std::floor(last_u / 2.0), mid_v = std::floor(last_v / 2.0);
  const Eigen::Vector2d h_points[6] = {{0, 0},      {0, mid_v},      {0, last_v},
                                       {last_u, 0}, {last_u, mid_v}, {last_u, last_v}};
  const Eigen::Vector2d v_points[6] = {{0, 0},      {mid_u, 0},      {last_u, 0},
                                       {0, last_v}, {mid_u, last_v}, {last_u, last_v}};
  double h_min = 1, h_max = -1, v_min = 1, v_max = -1;
  for (int i = 0; i < 6; ++i) {
    VGM_ASSIGN_OR_RETURN(const Ray h_ray, PixelToRay(model, h_points[i]));
    const Eigen::Vector3d hd = h_ray.direction_Rover;
    const double hc = a.dot((hd - down.dot(hd) * down).normalized());
    h_min = std::min(h_min, hc);
    h_max = std::max(h_max, hc);
    VGM_ASSIGN_OR_RETURN(const Ray v_ray, PixelToRay(model, v_points[i]));
    const Eigen::Vector3d vd = v_ray.direction_Rover;
    const double vc = a.dot((vd - right.dot(vd) * right).normalized());
    v_min = std::min(v_min, vc);
    v_max = std::max(v_max, vc);
  }
  double cos_h = options.minimize_fov ? h_max : h_min;
  double cos_v = options.minimize_fov ? v_max : v_min;
  cos_h = std::max(cos_h, std::cos(options.limit_fov));
  cos_v = std::max(cos_v, std::cos(options.limit_fov));
  if (!(cos_h > 0.0 && cos_h < 1.0 && cos_v > 0.0 && cos_v < 1.0)) {
    return NoSolution("linearize: the field of view reaches 90 degrees; no linear model spans it");
  }
  const double scale_h = (out_w / 2.0) * cos_h / std::sqrt(1 - cos_h * cos_h);
  const double scale_v = (out_h / 2.0) * cos_v / std::sqrt(1 - cos_v * cos_v);

  CameraModel out;
  out.kind = CameraModelKind::kCahv;
  out.width = out_w;
  out.height = out_h;
  out.c = model.c;
  out.a = a;
  out.o = a;
  out.h = scale_h * right + (out_w - 1) / 2.0 * a;
  out.v = scale_v * down + (out_h - 1) / 2.0 * a;
  return out;
}

}  // namespace vgm
