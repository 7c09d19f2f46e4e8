// Observation through images: what the simulated hazcams see of the fiducial plate is rendered
// and run through the detector, so a data set exercises render -> detect -> fit -> propose.
#pragma once

#include <optional>
#include <random>
#include <string>

#include "vgm/imaging/render.h"
#include "vgm/sim/simulated_truth.h"

namespace vgm {

struct ImagingOptions {
  ConditionRanges conditions;  // light, blur, noise, shadows, occlusion drawn per image
  // A refused detection is retaken under freshly drawn conditions, as an operator would
  // re-image; after this many takes the sample fails.
  int max_takes = 4;
  double search_radius_px = 40;  // around the kinematic prediction
  std::string image_dir;         // where the PNGs go; empty: not written
  // The true arm's links, boxes link_width across, are drawn in every image. With a sun, they
  // cast their shadows on the plate instead of the drawn shadow edge of `conditions`.
  std::optional<Sun> sun;
  double link_width = 0.06;  // m
  // A target whose every take is refused comes back with `refused` set instead of failing:
  // under a fixed sun a link's shadow stays where it is however often the plate is re-imaged.
  // Without it a refused target fails the data set, unless the links hide part of its plate in
  // that view: then it is left out all the same.
  bool leave_out_refused = false;
};

struct ImagedSample {
  Sample sample;  // q as reported, uv as detected
  int retakes = 0;
  Eigen::Vector2d error_px[2];  // detected minus the plate centre's true image, left and right
  int link_shadowed = 0;        // views (of 2) where a link's shadow crosses the plate
  std::string refused;  // left out (see leave_out_refused): the camera and reason, else empty
};

// Renders both true cameras' view of the plate at the executed pose (the true arm's link angles)
// and detects it near where the nominal models predict it from the reported joints. Writes
// <image_dir>/<stem>_left.png and _right.png (the last take) when image_dir is set.
// kNoSolution naming the camera and the detector's reason when every take is refused (unless
// leave_out_refused) or the plate is not in both images with margin_px to spare.
StatusOr<ImagedSample> ObserveByImaging(const SimulatedTruth& truth, const Execution& execution,
                                        std::mt19937_64& rng, double margin_px,
                                        const ImagingOptions& options, const std::string& stem);

}  // namespace vgm
