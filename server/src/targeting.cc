#include "vgm/server/targeting.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <tuple>

#include "vgm/camera/projection.h"
#include "vgm/common/display_text.h"
#include "vgm/imaging/epipolar_match.h"
#include "vgm/imaging/image.h"
#include "vgm/stereo/triangulate.h"

namespace vgm {
namespace {

std::string Px(const Eigen::Vector2d& uv) {
  char text[64];
  std::snprintf(text, sizeof(text), "(%.2f, %.2f)", uv.x(), uv.y());
  return text;
}

}  // namespace

Targeting::Targeting(ObservationRepository* observations, TargetRepository* targets,
                     NominalSystem nominal, GroundConfig::StereoMatch match)
    : observations_(observations), targets_(targets), nominal_(std::move(nominal)), match_(match) {}

StatusOr<GroundTarget> Targeting::Designate(const GroundUser& user, const DesignateArgs& args) {
  VGM_RETURN_IF_ERROR(CheckName("name", args.name, kMaxTargetName));
  // Names differ by more than case: "Rock 1" and "rock 1" are one rock to a person.
  VGM_ASSIGN_OR_RETURN(const std::vector<GroundTarget> existing, targets_->Targets());
  for (const GroundTarget& t : existing) {
    if (t.name.size() == args.name.size() &&
        std::equal(t.name.begin(), t.name.end(), args.name.begin(), [](char a, char b) {
          return std::tolower(static_cast<unsigned char>(a)) ==
                 std::tolower(static_cast<unsigned char>(b));
        })) {
      return Conflict("name: '" + args.name + "' is taken by target " + std::to_string(t.id) +
                      " ('" + t.name + "')");
    }
  }
  GroundTarget target;
  target.name = args.name;
  target.designated_by = user.name;
  target.uv_left = args.uv_left;
  if (!nominal_.left.ContainsPixel(args.uv_left)) {
    return NoSolution("target '" + args.name + "': left pixel " + Px(args.uv_left) +
                      " is outside the left image (" + std::to_string(nominal_.left.width) + "x" +
                      std::to_string(nominal_.left.height) + ")");
  }
  if (args.uv_right) {
    target.uv_right = *args.uv_right;
    // The pair it was read from, when named, goes into the target's history; it must exist.
    if (args.image_plan != 0) {
      VGM_ASSIGN_OR_RETURN(auto image,
                           observations_->FindImage(args.image_plan, args.image_pose, "left"));
      if (!image) {
        return NotFound("image: plan " + std::to_string(args.image_plan) + " pose " +
                        std::to_string(args.image_pose) + " has no downlinked image");
      }
      target.image_plan = args.image_plan;
      target.image_pose = args.image_pose;
    }
  } else {
    VGM_ASSIGN_OR_RETURN(const MatchView view,
                         Match(args.uv_left, args.image_plan, args.image_pose));
    if (!view.match.ok()) {
      return view.match.WithContext("target '" + args.name + "' on plan " +
                                    std::to_string(view.image_plan) + " pose " +
                                    std::to_string(view.image_pose));
    }
    target.uv_right = view.result.uv_right;
    target.correlation_score = view.result.score;
    target.image_plan = view.image_plan;
    target.image_pose = view.image_pose;
  }
  if (!nominal_.right.ContainsPixel(target.uv_right)) {
    return NoSolution("target '" + args.name + "': right pixel " + Px(target.uv_right) +
                      " is outside the right image");
  }
  // Only the point and the rays' miss are used here, not its covariance (sigma 0).
  auto point = Triangulate(nominal_.left, nominal_.right, target.uv_left, target.uv_right, 0.0);
  if (!point.ok()) return point.status().WithContext("target '" + args.name + "'");
  // The rays must meet: where the point they nearly share projects, against the pixels.
  const auto left = ProjectToPixel(nominal_.left, point->p_Rover);
  const auto right = ProjectToPixel(nominal_.right, point->p_Rover);
  const double off_left = left.ok() ? (*left - target.uv_left).norm() : HUGE_VAL;
  const double off_right = right.ok() ? (*right - target.uv_right).norm() : HUGE_VAL;
  if (std::max(off_left, off_right) > match_.max_reprojection_px) {
    char text[320];
    std::snprintf(text, sizeof(text),
                  "target '%s': the left and right pixels are not of one point: their rays miss "
                  "each other by %.1f mm, and the point between them is %.2f px from the left "
                  "pixel and %.2f px from the right (at most %.2f px: max_reprojection_px)",
                  args.name.c_str(), 1000 * point->miss_distance, off_left, off_right,
                  match_.max_reprojection_px);
    return NoSolution(text);
  }
  target.p_Rover = point->p_Rover;
  VGM_ASSIGN_OR_RETURN(target.id, targets_->InsertTarget(target));
  return target;
}

StatusOr<MatchView> Targeting::Match(const Eigen::Vector2d& uv_left, uint64_t image_plan,
                                     int image_pose) {
  if (!nominal_.left.ContainsPixel(uv_left)) {
    return InvalidInput("left pixel " + Px(uv_left) + " is outside the left image (" +
                        std::to_string(nominal_.left.width) + "x" +
                        std::to_string(nominal_.left.height) + ")");
  }
  MatchView view;
  view.image_plan = image_plan;
  view.image_pose = image_pose;
  if (image_plan == 0) {
    VGM_ASSIGN_OR_RETURN(auto newest, observations_->NewestPair());
    if (!newest) return NoSolution("no downlinked stereo pair to match the left pixel in");
    std::tie(view.image_plan, view.image_pose) = *newest;
  }
  const std::string where =
      "plan " + std::to_string(view.image_plan) + " pose " + std::to_string(view.image_pose);
  GrayImage images[2];
  const char* names[2] = {"left", "right"};
  for (int k = 0; k < 2; ++k) {
    VGM_ASSIGN_OR_RETURN(auto image,
                         observations_->FindImage(view.image_plan, view.image_pose, names[k]));
    if (!image) return NotFound(where + ": no " + std::string(names[k]) + " image");
    if (!image->ok) {
      return InvalidInput(where + ": the " + std::string(names[k]) + " image was refused (" +
                          image->reason + ")");
    }
    VGM_ASSIGN_OR_RETURN(images[k], DecodePng(image->png, where));
  }
  constexpr int kCurvePoints = 200;  // a smooth line at any zoom a person uses
  VGM_ASSIGN_OR_RETURN(view.epipolar_curve,
                       EpipolarCurve(nominal_.left, nominal_.right, uv_left, match_.range_min_m,
                                     match_.range_max_m, kCurvePoints));
  EpipolarMatchOptions options;
  options.range_min_m = match_.range_min_m;
  options.range_max_m = match_.range_max_m;
  options.half_window_px = match_.half_window_px;
  options.min_score = match_.min_score;
  options.min_margin = match_.min_margin;
  auto match =
      MatchAlongEpipolar(images[0], images[1], nominal_.left, nominal_.right, uv_left, options);
  if (!match.ok()) {
    if (match.status().code() != StatusCode::kNoSolution) return match.status().WithContext(where);
    view.match = match.status();
    return view;
  }
  view.result = *match;
  if (auto point = Triangulate(nominal_.left, nominal_.right, uv_left, match->uv_right, 0.0);
      point.ok()) {
    view.p_Rover = point->p_Rover;
  }
  return view;
}

}  // namespace vgm
