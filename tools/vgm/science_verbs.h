// The science verbs of `vgm`: simulate, fit, propose, evaluate.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>

#include "vgm/common/status.h"

namespace vgm::cli {

struct SimulateOptions {
  std::string testbed_dir;
  std::string out_dir;
  uint64_t seed = 1;
  std::string errors = "all";
  std::string forms = "default";  // ErrorForms::Parse
  bool images = false;  // pixels from rendered images through the detector (DATASET/images)
  // With --images: the sun's azimuth (from +x toward +y) and elevation (deg), fixed for the data
  // set, the arm's links casting its shadows; empty: a drawn shadow edge on 30 % of images.
  std::string sun_deg;
};
Status Simulate(const SimulateOptions& options, std::ostream& out);

struct FitVerbOptions {
  std::string dataset_dir;
  std::string algorithm;
  std::string train_path;  // default: DATASET/train.csv
  std::string out_dir;
};
Status Fit(const FitVerbOptions& options, std::ostream& out);

struct ProposeOptions {
  std::string dataset_dir;
  std::string model_dir;
  std::string online_path;       // samples already executed for these targets, newest last
  bool with_prediction = false;  // adds the column predicted_residual_mm
};
Status Propose(const ProposeOptions& options, std::istream& in, std::ostream& out);

struct EvaluateVerbOptions {
  std::string dataset_dir;
  std::string sizes;       // "1,5,10,25,50"
  std::string algorithms;  // default: the paper's four
  uint64_t seed = 1;
  std::string json_path;
  bool online = false;  // the online study (Figs. 7 and 8) instead of the static one
  int targets = 4;      // the online study's test targets
};
Status Evaluate(const EvaluateVerbOptions& options, std::ostream& out);

}  // namespace vgm::cli
