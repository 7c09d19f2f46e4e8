// Data sets (docs/interfaces.md §4): the nominal models and the samples of the paper's protocol.
// A sample is one arm pose: the joint angles the arm reported and the fiducial's detected pixels.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "vgm/arm/dh_chain.h"
#include "vgm/camera/camera_model.h"
#include "vgm/common/status.h"

namespace vgm {

struct Sample {
  Eigen::VectorXd q;  // reported joint angles (rad)
  Eigen::Vector2d uv_left;
  Eigen::Vector2d uv_right;
  // The side each joint was driven toward at the end of the move (+1 increasing, -1 decreasing,
  // 0 not known): what backlash depends on. Empty when the data do not record it.
  Eigen::VectorXd approach;
};

// The nominal models every algorithm starts from.
struct NominalSystem {
  CameraModel left;
  CameraModel right;
  ArmModel arm;
};

struct Dataset {
  std::string dir;
  NominalSystem nominal;
  std::vector<Sample> train;
  std::vector<Sample> test;
};

StatusOr<NominalSystem> ReadNominalSystem(const std::string& dir);
// Writes dir/{left.cahvore, right.cahvore, arm.json}, creating dir: what ReadNominalSystem reads.
Status WriteNominalSystem(const NominalSystem& system, const std::string& dir);
// Reads dir/{left.cahvore, right.cahvore, arm.json, train.csv, test.csv}.
StatusOr<Dataset> ReadDataset(const std::string& dir);

// Sample CSV: q1..qN,ul,vl,ur,vr. Rows with a joint outside its limits or a pixel outside the
// image are refused with file and line.
StatusOr<std::vector<Sample>> ParseSamples(const std::string& text, const std::string& source,
                                           const NominalSystem& system);
// Reads a sample CSV and, when it exists, its approach file (ApproachPath).
StatusOr<std::vector<Sample>> ReadSamples(const std::string& path, const NominalSystem& system);
std::vector<std::string> SampleColumns(int num_joints);
std::string FormatSamples(const std::vector<Sample>& samples, int num_joints);

// The optional companion of a sample file X.csv: X_approach.csv, a1..aN per sample row, each
// -1, 0 or 1 (Sample::approach). Kept apart so that the sample CSV's columns stay the contract's.
std::string ApproachPath(const std::string& samples_path);
// Sets each sample's approach from the approach CSV's rows (one per sample, in order).
Status ParseApproach(const std::string& text, const std::string& source, int num_joints,
                     std::vector<Sample>* samples);
// The approach CSV of `samples`; empty when none of them records its approach.
std::string FormatApproach(const std::vector<Sample>& samples, int num_joints);
// Writes the sample CSV at `path` and, when the samples record their approach, its approach file.
Status WriteSamples(const std::string& path, const std::vector<Sample>& samples, int num_joints);

}  // namespace vgm
