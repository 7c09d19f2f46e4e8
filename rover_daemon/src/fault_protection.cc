#include "vgm/rover/fault_protection.h"

#include <cmath>
#include <sstream>

namespace vgm {
namespace {

std::string Mm(double metres) {
  std::ostringstream out;
  out.precision(1);
  out << std::fixed << metres * 1000 << " mm";
  return out.str();
}

}  // namespace

FaultProtection::FaultProtection(DhChain chain, FaultProtectionOptions options)
    : chain_(std::move(chain)), options_(std::move(options)) {
  VGM_CHECK(options_.max_joint_step_rad > 0 && options_.path_resolution_rad > 0);
  VGM_CHECK(options_.segment_spacing_m > 0 && options_.link_radius_m >= 0);
}

Status FaultProtection::CheckPose(const Eigen::VectorXd& q, const std::string& where) const {
  const std::vector<Eigen::Vector3d> points = chain_.SkeletonPoints(q);
  const double r = options_.link_radius_m;
  // Skip the base's first segment: the arm's mount is on the rover body by design.
  for (size_t k = 2; k < points.size(); ++k) {
    const Eigen::Vector3d& a = points[k - 1];
    const Eigen::Vector3d& b = points[k];
    const int samples =
        1 + static_cast<int>(std::ceil((b - a).norm() / options_.segment_spacing_m));
    for (int s = 0; s <= samples; ++s) {
      const Eigen::Vector3d p = a + (b - a) * (double(s) / samples);
      if (options_.has_ground && p.z() + r > options_.ground_z_Rover) {
        return InvalidInput(where + ": the arm comes within " +
                            Mm(options_.ground_z_Rover - p.z()) + " of the ground plane (z " +
                            Mm(options_.ground_z_Rover) + "; link radius " + Mm(r) + ")");
      }
      for (const KeepOutBox& box : options_.keep_out) {
        if ((p.array() > (box.min_Rover.array() - r)).all() &&
            (p.array() < (box.max_Rover.array() + r)).all()) {
          std::ostringstream at;
          at.precision(3);
          at << std::fixed << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
          return InvalidInput(where + ": the arm enters keep-out volume '" + box.name + "' at " +
                              at.str() + " (rover frame, m)");
        }
      }
    }
  }
  return Status::Ok();
}

Status FaultProtection::CheckPath(const Eigen::VectorXd& q_start,
                                  const std::vector<Eigen::VectorXd>& poses) const {
  const ArmModel& arm = chain_.model();
  auto check_size = [&](const Eigen::VectorXd& q, const std::string& where) -> Status {
    if (q.size() != arm.NumJoints()) {
      return InvalidInput(where + ": " + std::to_string(q.size()) + " joint values, the arm has " +
                          std::to_string(arm.NumJoints()));
    }
    if (!q.allFinite()) return InvalidInput(where + ": a joint value is not finite");
    return Status::Ok();
  };
  VGM_RETURN_IF_ERROR(check_size(q_start, "start pose"));
  VGM_RETURN_IF_ERROR(CheckPose(q_start, "start pose"));
  const Eigen::VectorXd* previous = &q_start;
  for (size_t w = 0; w < poses.size(); ++w) {
    const Eigen::VectorXd& q = poses[w];
    const std::string where = "pose " + std::to_string(w);
    VGM_RETURN_IF_ERROR(check_size(q, where));
    VGM_RETURN_IF_ERROR(arm.CheckLimits(q).WithContext(where));
    const Eigen::VectorXd step = q - *previous;
    Eigen::Index joint = 0;
    const double largest = step.cwiseAbs().maxCoeff(&joint);
    if (largest > options_.max_joint_step_rad) {
      std::ostringstream out;
      out << where << ": joint " << joint + 1 << " (" << arm.joints[joint].name << ") steps "
          << largest << " rad, more than the " << options_.max_joint_step_rad << " rad limit";
      return InvalidInput(out.str());
    }
    const int samples =
        std::max(1, static_cast<int>(std::ceil(largest / options_.path_resolution_rad)));
    for (int s = 1; s <= samples; ++s) {
      const double t = double(s) / samples;
      const std::string here =
          s == samples ? where : where + " (on the way, " + std::to_string(int(100 * t)) + "%)";
      VGM_RETURN_IF_ERROR(CheckPose(*previous + t * step, here));
    }
    previous = &q;
  }
  return Status::Ok();
}

}  // namespace vgm
