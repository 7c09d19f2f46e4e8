// Finds the fiducial's centre, the saddle where the plate's four checker quadrants meet, to a
// small fraction of a pixel in real, unevenly lit images.
//
// Candidates are the strongest ChESS responses (Bennett & Lasenby 2014) in the search window.
// Each is refined by fitting the checker's two boundary lines through it: gradient pixels are
// split by orientation, each line is a robust weighted total-least-squares fit to its pixels and
// the centre is their intersection. A line must reverse its step at the centre, which a shadow
// edge, a plate border or an ordinary corner does not. A candidate is accepted only when the
// two lines explain most of the gradient energy, the quadrants alternate dark and bright with a
// contrast well above the noise, the edges are sharp and most of the plate is visible;
// otherwise the detector says which test failed rather than return a doubtful point.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "vgm/common/status.h"
#include "vgm/imaging/image.h"

namespace vgm {

struct DetectOptions {
  std::optional<Eigen::Vector2d> near;  // a prediction (e.g. kinematic); else the whole image
  double radius_px = 40;                // how far from `near` the centre may be
};

struct FiducialDetection {
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  double uv_sigma_px = 0;       // the centre's standard error from the fit, worst direction
  double confidence = 0;        // (0, 1]: product of the acceptance tests' margins
  double contrast = 0;          // bright minus dark quadrant level, fraction of full scale
  double noise = 0;             // pixel noise estimated on the plate, fraction of full scale
  double edge_sigma_px = 0;     // blur of the boundary edges (Gaussian sigma), from the fit
  double print_contrast = 0;    // bright over dark quadrant level in the same light
  double explained = 0;         // fraction of the window's gradient energy on the two lines
  double visible_fraction = 0;  // estimated from where the boundary lines end
  double line_angle = 0;        // angle between the two boundary lines (rad)
  double window_px = 0;         // radius of the line-fit window
  double fit_rms = 0;           // robust residual of the checker model, fraction of full scale
  bool shadow_edge = false;     // a shadow edge crossed the window and was allowed for
};

// kNoSolution ("fiducial not found: ...") with the reason when no candidate passes; kInvalidInput
// for a bad search window.
StatusOr<FiducialDetection> DetectFiducial(const GrayImage& image, const DetectOptions& options);

}  // namespace vgm
