// The imaging verbs of `vgm`: detect (docs/interfaces.md §5), render and detect-sweep.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "vgm/common/status.h"

namespace vgm::cli {

struct DetectVerbOptions {
  std::string image_path;
  std::string near;  // "u,v"; empty: the whole image
  double radius_px = 40;
};
// Writes "u,v,confidence" and one row; the measurements behind it go to `log`.
Status Detect(const DetectVerbOptions& options, std::ostream& out, std::ostream& log);

struct RenderVerbOptions {
  std::string testbed_dir;
  std::string camera = "left";
  std::string joints;  // "q1,...,qN"
  std::string target;  // "x,y,z": the plate centre, turned toward the cameras
  std::string out_path;
  uint64_t seed = 1;
  int bit_depth = 8;
  bool random_conditions = false;  // exposure, light gradient, blur, noise drawn from the seed
  bool shadow = false;             // a shadow edge across the plate through its centre
  double occlusion = 0;            // fraction of the plate hidden
};
// Writes the PNG and, on `out`, the plate centre's exact image "u,v".
Status Render(const RenderVerbOptions& options, std::ostream& out);

struct DetectSweepOptions {
  std::string testbed_dir;
  int poses = 120;
  int blank = 60;
  uint64_t seed = 1;
  double shadow_probability = 0.3;      // of a shadow edge across the plate
  double occlusion_probability = 0.2;   // of a foreground occluder
  double saturation_probability = 0.0;  // of an over-exposure that clips the white squares
  // Of the sun placed so that one of the arm's links (boxes along its skeleton) shadows part of
  // the plate, the sun between these elevations (deg).
  double arm_shadow_probability = 0.0;
  std::string sun_elevation_deg = "5,85";  // MIN,MAX
  int bit_depth = 0;                       // 8, 12 or 16; 0 alternates 8 and 16
  std::string json_path;
  // If set, each refused plate's image (and each found more than 0.1 px off) is written there
  // (pose_N.png, which `vgm detect --near` reproduces) with refused.csv naming the pose, camera,
  // true centre and reason (or error), and sheet.png
  // shows them side by side (64 x 64 px around each centre, enlarged), in that order.
  std::string refused_dir;
};
// The detector's accuracy across the testbed's workspace under varied light, noise, shadows and
// occlusion, and its false detections on images without the fiducial.
Status DetectSweep(const DetectSweepOptions& options, std::ostream& out);

}  // namespace vgm::cli
