// The testbed's data-collection grid (grid.json): every combination of its x, y and z values.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "vgm/common/status.h"

namespace vgm {

// Points in x-major order (x outermost, z innermost), rover frame.
StatusOr<std::vector<Eigen::Vector3d>> ReadGrid(const std::string& path);

}  // namespace vgm
