// Targeting: a science user's pixel becomes a target, its right pixel given or found by the
// epipolar match in a downlinked stereo pair, triangulated by the nominal cameras.
#pragma once

#include <optional>

#include "vgm/imaging/epipolar_match.h"
#include "vgm/io/dataset.h"
#include "vgm/server/config.h"
#include "vgm/storage/ground_repositories.h"

namespace vgm {

struct DesignateArgs {
  std::string name;
  Eigen::Vector2d uv_left = Eigen::Vector2d::Zero();
  std::optional<Eigen::Vector2d> uv_right;  // absent: matched in the stereo pair
  uint64_t image_plan = 0;                  // 0: the newest downlinked pair
  int image_pose = 0;
};

// One left pixel's epipolar match in a stored pair, without designating anything.
struct MatchView {
  uint64_t image_plan = 0;
  int image_pose = 0;
  Status match = Status::Ok();  // kNoSolution: no unambiguous match (the message says why)
  EpipolarMatch result;         // when match is ok
  std::optional<Eigen::Vector3d> p_Rover;       // the match triangulated (nominal cameras)
  std::vector<Eigen::Vector2d> epipolar_curve;  // in the right image, through the working range
};

constexpr size_t kMaxTargetName = 64;

class Targeting {
 public:
  Targeting(ObservationRepository* observations, TargetRepository* targets, NominalSystem nominal,
            GroundConfig::StereoMatch match);
  StatusOr<GroundTarget> Designate(const GroundUser& user, const DesignateArgs& args);
  // A bad pixel or pair is an error; a pair without an unambiguous match is a MatchView whose
  // `match` says why.
  StatusOr<MatchView> Match(const Eigen::Vector2d& uv_left, uint64_t image_plan, int image_pose);

 private:
  ObservationRepository* observations_;
  TargetRepository* targets_;
  const NominalSystem nominal_;
  const GroundConfig::StereoMatch match_;
};

}  // namespace vgm
