#include "vgm/io/grid.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "vgm/io/text.h"

namespace vgm {

StatusOr<std::vector<Eigen::Vector3d>> ReadGrid(const std::string& path) {
  const auto text = ReadFile(path);
  if (!text) return InvalidInput(path + ": cannot read the grid file");
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(*text);
  } catch (const nlohmann::json::exception& e) {  // syntax, or a number out of range
    return InvalidInput(path + ": not valid JSON: " + e.what());
  }
  std::vector<double> axes[3];
  const char* names[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    if (!root.is_object() || !root.contains(names[k]) || !root[names[k]].is_array() ||
        root[names[k]].empty()) {
      return InvalidInput(path + ": field '" + names[k] + "': expected an array of numbers");
    }
    for (const auto& value : root[names[k]]) {
      if (!value.is_number() || !std::isfinite(value.get<double>())) {
        return InvalidInput(path + ": field '" + names[k] + "': " + value.dump() +
                            " is not a finite number");
      }
      axes[k].push_back(value.get<double>());
    }
  }
  std::vector<Eigen::Vector3d> grid;
  for (double x : axes[0]) {
    for (double y : axes[1]) {
      for (double z : axes[2]) grid.emplace_back(x, y, z);
    }
  }
  return grid;
}

}  // namespace vgm
