// A simulated "true" rover: cameras and arm that differ from the nominal models the way a real
// rover's do after launch, landing and thermal cycling (the paper's Sections 1.2 and 2.1.2,
// data/testbed/README.md), plus what no DH table or camera model holds: gravity droop, backlash,
// encoder quantisation, trajectory-generator errors and quantised fiducial detection.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "vgm/common/status.h"
#include "vgm/io/dataset.h"

namespace vgm {

// Each error source can be switched on alone, so a study can show which method wins where.
struct ErrorSources {
  bool camera = true;         // per-camera: focal length, principal point, R, E, small pointing
  bool mount = true;          // the pair moved together: rotation and shift
  bool joint_offsets = true;  // theta offsets
  bool link_lengths = true;   // a, d
  bool twists = true;         // alpha
  bool base = true;           // arm base position
  bool droop = true;          // gravity deflection proportional to the gravity torque
  bool backlash = true;       // deadband that depends on the approach direction
  bool quantization = true;   // encoder resolution
  bool trajectory = true;     // occasional trajectory-generator errors (execution only)
  bool detection = true;      // detector noise, reported to the nearest 0.1 px

  static const std::vector<std::string>& Names();
  // "all", "none", or a comma-separated list of Names().
  static StatusOr<ErrorSources> Parse(const std::string& list);
  std::string ToString() const;
};

// How each physical effect is simulated. More than one form per effect, so that no fit is tuned
// to one simulator's structure; the default forms are the ones above.
struct ErrorForms {
  // joint: every joint yields by one compliance times the gravity torque of a mass at the tool;
  // payload: per-joint compliances (0.3-1.7 x) and the torque of the links' own masses as well;
  // bending: the links bend, the tool sags along gravity with the cube of its horizontal reach
  // (no joint deflection holds it).
  std::string droop = "joint";
  // deadband: the links lag by half a deadband on the side of the approach; hysteresis:
  // per-joint deadbands (0.5-1.5 x) and a wind-up lag growing with the distance travelled.
  std::string backlash = "deadband";
  bool thermal = false;         // the links expand: a, d and the tool point scaled by alpha dT
  bool bar_flex = false;        // the camera bar bends: each camera turns about the baseline
  bool detection_bias = false;  // the detector is biased along the plate's tilt from the view
  double scale = 1;             // every perturbation size (not the sensors') times this

  // "default", or a comma-separated list: droop=joint|payload|bending,
  // backlash=deadband|hysteresis, thermal, bar_flex, detection_bias, scale=X (0 < X <= 4).
  static StatusOr<ErrorForms> Parse(const std::string& list);
  std::string ToString() const;
};

struct TruthParameters {
  double droop_rad_per_m = 0;  // joint deflection per metre of gravity lever arm
  double backlash_rad = 0;     // full width of the deadband
  double encoder_step_rad = 0;
  double trajectory_error_max_rad = 0;
  double trajectory_error_probability = 0;
  double detection_sigma_px = 0;
  double detection_quantum_px = 0;
  Eigen::Vector3d gravity_Rover = Eigen::Vector3d::UnitZ();  // z is down
  ErrorForms forms;
  std::vector<double> joint_factor;  // per joint: droop=payload's compliances, hysteresis widths
  double link_mass_per_m = 0;        // droop=payload: link mass per metre, in tool payloads
  double bending_per_m2 = 0;         // droop=bending: sag = this x horizontal reach^3 (m^-2)
  double windup = 0;                 // backlash=hysteresis: lag per radian travelled
  double detection_bias_px = 0;      // detection_bias: px at a 90 deg tilt
};

// One executed arm command.
struct Execution {
  Eigen::VectorXd q_motor;     // where the joint servos ended (encoder side)
  Eigen::VectorXd q_reported;  // what the encoders report (quantised)
  Eigen::VectorXd q_link;      // the links' true angles (backlash, droop)
  Eigen::Vector3d p_Rover;     // the fiducial's true position
  Eigen::VectorXd approach;    // the side each servo was driven toward (+1, -1, 0)
};

class SimulatedTruth {
 public:
  SimulatedTruth(NominalSystem nominal, NominalSystem truth, TruthParameters parameters,
                 ErrorSources sources);

  // Draws a truth from the nominal models; the sizes are data/testbed/README.md's.
  static SimulatedTruth Draw(const NominalSystem& nominal, const ErrorSources& sources,
                             uint64_t seed, const ErrorForms& forms = {});

  const NominalSystem& nominal() const { return nominal_; }
  const NominalSystem& truth() const { return truth_; }
  const TruthParameters& parameters() const { return parameters_; }
  const ErrorSources& sources() const { return sources_; }
  // Every move starts from the stow pose (the middle of each joint's range); backlash takes
  // up the side of the approach from there.
  const Eigen::VectorXd& stow() const { return stow_; }

  // Commands q (within the limits) from stow; `rng` draws the trajectory error.
  Execution Execute(const Eigen::VectorXd& q_command, std::mt19937_64& rng) const;
  // The true fiducial position for given servo angles approached from stow (no random error).
  Execution Settle(const Eigen::VectorXd& q_motor) const;
  // The same for servos that last moved in the given directions (+1, -1 or 0 per joint), as a
  // controller that moves from pose to pose sees it.
  Execution Settle(const Eigen::VectorXd& q_motor, const Eigen::VectorXd& approach) const;
  // What the hazcams and the detector report for the fiducial at p_Rover; kNoSolution if it is
  // not in both images with `margin_px` to spare.
  StatusOr<Sample> Observe(const Execution& execution, std::mt19937_64& rng,
                           double margin_px) const;
  // The motor command that puts the true fiducial at p_Rover (the oracle's inverse).
  StatusOr<Eigen::VectorXd> SolveTrue(const Eigen::Vector3d& p_Rover,
                                      const Eigen::VectorXd& q_reference) const;

  // truth/{left.cahvore, right.cahvore, arm.json, truth.json}
  Status Write(const std::string& dir) const;
  static StatusOr<SimulatedTruth> Read(const std::string& dataset_dir);

 private:
  NominalSystem nominal_;
  NominalSystem truth_;
  TruthParameters parameters_;
  ErrorSources sources_;
  DhChain true_chain_;
  Eigen::VectorXd stow_;
  // The joints' deflection under gravity at link angles q (droop's joint and payload forms).
  Eigen::VectorXd DroopDeflection(const Eigen::VectorXd& q) const;
};

// A data set's truth as `vgm simulate` writes it: the true system and the true fiducial position
// of every test row (truth/test_truth.csv).
struct DatasetTruth {
  SimulatedTruth model;
  std::vector<Eigen::Vector3d> p_test_Rover;
};
// Reads dataset_dir/truth/; nothing (not an error) when the data set has no truth folder.
StatusOr<std::optional<DatasetTruth>> ReadDatasetTruth(const std::string& dataset_dir,
                                                       size_t test_count);

}  // namespace vgm
