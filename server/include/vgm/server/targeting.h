// Targeting: a science user's pixel becomes a target, its right pixel given or found by the
// epipolar match in a downlinked stereo pair, triangulated by the nominal cameras.
#pragma once

#include <optional>

#include "vgm/io/dataset.h"
#include "vgm/server/config.h"
#include "vgm/storage/ground_store.h"

namespace vgm {

struct DesignateArgs {
  std::string name;
  Eigen::Vector2d uv_left = Eigen::Vector2d::Zero();
  std::optional<Eigen::Vector2d> uv_right;  // absent: matched in the stereo pair
  uint64_t image_plan = 0;                  // 0: the newest downlinked pair
  int image_pose = 0;
};

class Targeting {
 public:
  Targeting(GroundStore* store, NominalSystem nominal, GroundConfig::StereoMatch match);
  StatusOr<GroundTarget> Designate(const GroundUser& user, const DesignateArgs& args);

 private:
  GroundStore* store_;
  const NominalSystem nominal_;
  const GroundConfig::StereoMatch match_;
};

}  // namespace vgm
