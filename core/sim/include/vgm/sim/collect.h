// The paper's data collection (its Section 3.1.1) on a simulated truth: the arm is commanded to
// each grid target through the nominal IK, with the fiducial turned toward the hazcams (it must
// be seen), the truth executes and the hazcams observe; the
// target farthest from the grid's centre is excluded and the rest split at random into training
// and test halves (50 / 49 for the 100-point grid).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "vgm/sim/imaging.h"
#include "vgm/sim/simulated_truth.h"

namespace vgm {

struct Collection {
  std::vector<Sample> train, test;
  std::vector<Eigen::Vector3d> train_p_true_Rover, test_p_true_Rover;
  size_t excluded = 0;  // grid index
  std::vector<size_t> train_grid_index, test_grid_index;
  // Through images only: retaken images, and each detection's error (left then right, px,
  // in grid order).
  int retakes = 0;
  int link_shadowed = 0;  // imaged views a link's shadow crosses (with ImagingOptions::sun)
  std::vector<double> detection_error_px;
  std::vector<size_t> detection_grid_index;  // the grid index of each detection_error_px pair
  // The targets left out of both halves (grid index and why): with
  // ImagingOptions::leave_out_refused, those every take of which was refused; through images,
  // those whose two views disagree (StereoOutliers).
  std::vector<std::pair<size_t, std::string>> refused;
};

// Fails (naming the grid target) if a target is out of reach or not seen by both cameras with
// `margin_px` to spare: nothing is silently dropped. With `imaging`, the pixels come from
// rendered images through the detector (ObserveByImaging; images named grid_NNN_left.png), and
// the pairs whose views disagree are left out (StereoOutliers).
StatusOr<Collection> CollectGrid(const SimulatedTruth& truth,
                                 const std::vector<Eigen::Vector3d>& grid, uint64_t seed,
                                 double margin_px = 20.0, const ImagingOptions* imaging = nullptr);

}  // namespace vgm
