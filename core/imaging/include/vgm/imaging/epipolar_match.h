// The right-image match of one left-image pixel: the left pixel's ray is walked through the
// working range, each point projected into the right camera (the epipolar curve, curved by the
// CAHVOR/CAHVORE distortion), and a window around the left pixel is compared with windows along
// the curve by zero-mean normalised cross-correlation (ZNCC). The best peak is refined to a
// fraction of a pixel along the curve; the match is refused when the window has no texture, the
// best score is weak, or a second, distinct peak scores nearly as well (repeated texture).
//
// Frames, units, pixel convention and names: docs/conventions.md.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "vgm/camera/camera_model.h"
#include "vgm/common/status.h"
#include "vgm/imaging/image.h"

namespace vgm {

struct EpipolarMatchOptions {
  double range_min_m = 0.2;  // along the left ray, from its origin
  double range_max_m = 5.0;
  int half_window_px = 7;     // the compared windows are (2h+1)^2
  double min_score = 0.8;     // ZNCC of an acceptable match
  double min_margin = 0.1;    // best minus the best distinct second peak
  double distinct_px = 3.0;   // peaks closer than this along the curve are the same peak
  double min_texture = 0.01;  // the left window's standard deviation, fraction of full scale
};

struct EpipolarMatch {
  Eigen::Vector2d uv_right = Eigen::Vector2d::Zero();
  double score = 0;         // ZNCC of the best peak
  double second_score = 0;  // of the best distinct other peak (-1 when there is none)
  double range_m = 0;       // along the left ray
  int samples = 0;          // curve points compared
};

// kNoSolution (saying which test failed, with the scores) when there is no unambiguous match;
// kInvalidInput when uv_left is not in the left image.
StatusOr<EpipolarMatch> MatchAlongEpipolar(const GrayImage& left, const GrayImage& right,
                                           const CameraModel& left_model,
                                           const CameraModel& right_model,
                                           const Eigen::Vector2d& uv_left,
                                           const EpipolarMatchOptions& options);

// The epipolar curve itself, for people: the left pixel's ray at `points` ranges spaced evenly in
// inverse range over [range_min_m, range_max_m], projected into the right camera; points that do
// not project are left out (the curve may be empty).
StatusOr<std::vector<Eigen::Vector2d>> EpipolarCurve(const CameraModel& left_model,
                                                     const CameraModel& right_model,
                                                     const Eigen::Vector2d& uv_left,
                                                     double range_min_m, double range_max_m,
                                                     int points);

}  // namespace vgm
