// `vgm demo TESTBED`: the geometry core end to end on a testbed's nominal models.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ostream>

#include "fmt.h"
#include "verbs.h"
#include "vgm/arm/dh_chain.h"
#include "vgm/camera/projection.h"
#include "vgm/io/dataset.h"
#include "vgm/io/grid.h"
#include "vgm/io/text.h"
#include "vgm/stereo/triangulate.h"

namespace vgm::cli {
Status Demo(const std::string& dir, std::ostream& out) {
  VGM_ASSIGN_OR_RETURN(NominalSystem system, ReadNominalSystem(dir));
  const CameraModel& left = system.left;
  const CameraModel& right = system.right;
  VGM_ASSIGN_OR_RETURN(const std::vector<Eigen::Vector3d> grid, ReadGrid(dir + "/grid.json"));
  const DhChain chain(std::move(system.arm));
  out << "vgm geometry demo: " << dir << "\n"
      << "  arm '" << chain.model().name << "', " << chain.NumJoints() << " joints; cameras "
      << KindName(left) << " " << left.width << "x" << left.height << ", baseline "
      << Fmt("%.1f", 1000 * (right.c - left.c).norm()) << " mm\n"
      << "  " << grid.size() << " grid targets (the paper's data-collection grid)\n\n";

  const auto start = std::chrono::steady_clock::now();
  int seen = 0, reached = 0;
  double stereo_max = 0, pixel_max = 0, ray_max = 0, arm_max = 0, sigma_range_max = 0;
  double sigma_sum = 0;
  for (const Eigen::Vector3d& p : grid) {
    auto uv_left = ProjectToPixel(left, p);
    auto uv_right = ProjectToPixel(right, p);
    if (uv_left.ok() && uv_right.ok() && left.ContainsPixel(*uv_left) &&
        right.ContainsPixel(*uv_right)) {
      ++seen;
      // T1 back from the pixels: the flight triangulation, with 0.1 px detection noise.
      auto point = Triangulate(left, right, *uv_left, *uv_right, 0.1);
      if (!point.ok()) return point.status();
      stereo_max = std::max(stereo_max, (point->p_Rover - p).norm());
      const double sigma = std::sqrt(point->covariance.trace());
      sigma_sum += sigma;
      sigma_range_max = std::max(sigma_range_max, sigma);
      VGM_ASSIGN_OR_RETURN(const Ray ray, PixelToRay(left, *uv_left));
      VGM_ASSIGN_OR_RETURN(const Eigen::Vector2d again,
                           ProjectToPixel(left, ray.origin_Rover + 0.7 * ray.direction_Rover));
      const Eigen::Vector3d on_ray =
          ray.origin_Rover + (p - ray.origin_Rover).dot(ray.direction_Rover) * ray.direction_Rover;
      ray_max = std::max(ray_max, (on_ray - p).norm());
      pixel_max = std::max(pixel_max, (again - *uv_left).norm());
    }
    // T3: inverse kinematics, then forward kinematics back.
    auto solution = chain.SolvePosition(p, chain.MidRange());
    if (solution.ok()) {
      ++reached;
      arm_max = std::max(arm_max, (chain.ToolPosition(solution->q) - p).norm());
    }
  }
  const double elapsed_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  out << "  seen by both cameras:   " << seen << " / " << grid.size() << "\n"
      << "  reached by the arm:     " << reached << " / " << grid.size() << "\n"
      << "  project -> triangulate: worst error " << Fmt("%.2e", stereo_max) << " m\n"
      << "  project -> unproject:   worst distance of the point from its ray "
      << Fmt("%.2e", ray_max) << " m; a point on the ray reprojects within "
      << Fmt("%.2e", pixel_max) << " px\n"
      << "  IK -> FK:               worst error " << Fmt("%.2e", arm_max) << " m\n"
      << "  stereo 1-sigma at 0.1 px detection noise: mean "
      << Fmt("%.2f", seen ? 1000 * sigma_sum / seen : 0.0) << " mm, worst "
      << Fmt("%.2f", 1000 * sigma_range_max) << " mm\n"
      << "  time: " << Fmt("%.1f", elapsed_ms) << " ms\n";
  if (seen != static_cast<int>(grid.size()) || reached != static_cast<int>(grid.size())) {
    return NoSolution("some grid targets are out of view or out of reach");
  }
  return Status::Ok();
}

}  // namespace vgm::cli
