// The VGM algorithms as the paper's Fig. 2 places them: each keeps the pipeline
//   uv -> T1 (cameras: triangulate) -> p -> T2 (+ correction) -> p_arm -> T3 (arm: IK) -> q
// and replaces one part of it: HIPS the cameras, EPEC the correction, DHTune the arm. All have
// the same two verbs, Fit (from samples) and Propose (for a stereo pixel target), so the ground
// server, `vgm evaluate` and the tests treat them alike.
#pragma once

#include <Eigen/Core>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "vgm/algorithms/dataset.h"
#include "vgm/common/status.h"

namespace vgm {

struct Proposal {
  Eigen::Vector2d uv_left, uv_right;  // the designated target
  Eigen::VectorXd q;                  // the joint command
  Eigen::Vector3d p_target_Rover;     // T1: the triangulated target
  Eigen::Vector3d p_command_Rover;    // T2: where the arm model is asked to go
  // Predicted 1-sigma distance between where the fiducial ends and the target (mm): the
  // designation's detection noise through the cameras plus the fitted models' own uncertainty
  // (their parameter covariance at the fit), to first order. It does not hold model
  // inadequacy (an error no parameter represents); auto's cross-validated residuals do.
  double predicted_residual_mm = 0;
};

// What a fit did, written to fit.json.
struct FitReport {
  std::string algorithm;
  int sample_count = 0;
  // RMS over the training samples of the algorithm's own mismatch (px for camera and arm fits:
  // the fiducial's reprojection; mm for EPEC: |P_kin - P_vis|), before and after the fit.
  double residual_before = 0;
  double residual_after = 0;
  std::string residual_unit;
  std::vector<int> downweighted;  // training rows (0-based) the robust loss discounted
  // auto only: each candidate's leave-one-out residual (mm, the paper's metric on the held-out
  // training sample), so planners know which prediction to trust.
  std::map<std::string, double> cross_validated_mm;
  std::map<std::string, double> cross_validated_se_mm;  // their standard errors
  std::string selected_by;                              // "auto" when chosen by cross-validation
};

struct FitOptions {
  double sigma_px = 0.1;  // the detector's stated 1-sigma accuracy
  // Residuals beyond this many sigma are down-weighted (Cauchy loss) and reported.
  double robust_sigmas = 5.0;
  // Per-sample weights of the least-squares fits (empty: all 1); the online forms use them.
  std::vector<double> weights;
};

class VgmAlgorithm {
 public:
  virtual ~VgmAlgorithm() = default;
  virtual std::string Name() const = 0;
  // Learns from `train` (any size from 0 upward) on top of the nominal models.
  virtual Status Fit(const NominalSystem& nominal, const std::vector<Sample>& train,
                     const FitOptions& options) = 0;
  // The joint command for a stereo pixel target.
  virtual StatusOr<Proposal> Propose(const Eigen::Vector2d& uv_left,
                                     const Eigen::Vector2d& uv_right) const;
  // The online form: `online` holds the poses already executed for this target, newest last.
  // By default (HIPS, DHTune) the model is refit with the samples re-weighted toward the
  // target (the paper's Section 2.1.2); EPEC overrides it. With no online samples it is Propose.
  virtual StatusOr<Proposal> ProposeOnline(const Eigen::Vector2d& uv_left,
                                           const Eigen::Vector2d& uv_right,
                                           const std::vector<Sample>& online) const;
  // Writes the model's standard files and fit.json into `dir` (INTERFACES.md §5).
  virtual Status Save(const std::string& dir) const = 0;
  const FitReport& report() const { return report_; }

 protected:
  // The pipeline's parts, set by Fit.
  NominalSystem models_;  // cameras for T1, arm for T3
  virtual Eigen::Vector3d Correction(const Eigen::Vector3d& /*p_target_Rover*/) const {
    return Eigen::Vector3d::Zero();
  }
  // The workspace covariance (m^2) that the fitted parameters' uncertainty adds to a proposal:
  // zero for a model that fits nothing.
  virtual Eigen::Matrix3d ModelCovariance(const Proposal& /*proposal*/) const {
    return Eigen::Matrix3d::Zero();
  }
  // Remembers the fit's inputs; IK resolves redundancy toward the training pose nearest the
  // target, and the online forms refit from them.
  void SetTrainingPoses(const NominalSystem& nominal, const std::vector<Sample>& train,
                        const FitOptions& options);
  // T3: joint angles that put the fiducial at p_Rover, near `reference`.
  virtual StatusOr<Eigen::VectorXd> SolveArm(const Eigen::Vector3d& p_Rover,
                                             const Eigen::VectorXd& reference) const;
  NominalSystem nominal_;
  std::vector<Sample> train_;
  FitOptions options_;
  // The detection noise the designation is assumed to carry (px): the stated sigma, or the
  // fit's a posteriori estimate of it.
  double detection_sigma_px_ = 0.1;
  Status SaveReport(const std::string& dir) const;
  FitReport report_;

 private:
  std::vector<Eigen::Vector3d> pose_positions_Rover_;  // nominal FK of each training pose
  std::vector<Eigen::VectorXd> poses_;
};

// "flight", "hips", "epec", "dhtune", "epec-interp", "joint", "auto".
StatusOr<std::unique_ptr<VgmAlgorithm>> MakeAlgorithm(const std::string& name);
const std::vector<std::string>& PaperAlgorithms();
// Every algorithm auto chooses from, simplest first (fewest fitted parameters): the paper's four
// and vgm's epec-interp and joint.
const std::vector<std::string>& CandidateAlgorithms();

// The IK reference for a target at p_Rover: an inverse-distance blend of the (up to) four
// training poses whose nominal FK positions are nearest, where the correction was learned; one
// pose alone would make the redundant configuration jump from target to target.
Eigen::VectorXd ReferencePose(const std::vector<Eigen::Vector3d>& positions_Rover,
                              const std::vector<Eigen::VectorXd>& poses,
                              const Eigen::Vector3d& p_Rover, const Eigen::VectorXd& fallback);

// The training rows whose reprojection error (both cameras, px) exceeds options.robust_sigmas
// times options.sigma_px: the ones a fit's robust loss discounted.
std::vector<int> DownweightedSamples(const NominalSystem& system,
                                     const std::vector<Eigen::Vector3d>& points,
                                     const std::vector<Sample>& samples, const FitOptions& options);

// RMS over samples of the reprojection error of p_i (px, both cameras).
double RmsReprojection(const NominalSystem& system, const std::vector<Eigen::Vector3d>& points,
                       const std::vector<Sample>& samples);

}  // namespace vgm
