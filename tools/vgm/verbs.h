// The `vgm` command line's verbs (docs/interfaces.md §5). Each reads CSV from `in`, writes CSV to
// `out` only when every row succeeded, and returns a Status that main turns into the exit code.
#pragma once

#include <iosfwd>
#include <optional>
#include <string>

#include "vgm/common/status.h"

namespace vgm::cli {

struct ProjectOptions {
  std::string model_path;
  bool allow_outside = false;  // emit pixels that fall outside the image
};
Status CameraProject(const ProjectOptions& options, std::istream& in, std::ostream& out);

struct UnprojectOptions {
  std::string model_path;
  bool allow_outside = false;  // accept pixels outside the image
};
Status CameraUnproject(const UnprojectOptions& options, std::istream& in, std::ostream& out);

Status CameraConvert(const std::string& in_path, const std::string& out_path);

struct TriangulateOptions {
  std::string left_path;
  std::string right_path;
  std::optional<double> sigma_px;  // adds the covariance columns
  bool allow_outside = false;
};
Status StereoTriangulate(const TriangulateOptions& options, std::istream& in, std::ostream& out);

Status ArmFk(const std::string& arm_path, std::istream& in, std::ostream& out);

struct IkOptions {
  std::string arm_path;
  std::string reference;  // "q1,...,qN"; empty: the middle of each joint's range
};
Status ArmIk(const IkOptions& options, std::istream& in, std::ostream& out);

// The geometry demo on a testbed folder: the grid through both cameras and back, and through
// the arm's IK and FK, with the worst round-trip errors.
Status Demo(const std::string& testbed_dir, std::ostream& out);

}  // namespace vgm::cli
