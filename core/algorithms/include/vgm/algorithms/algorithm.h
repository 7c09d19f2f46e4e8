// The VGM algorithms as the paper's Fig. 2 places them: each keeps the pipeline
//   uv -> T1 (cameras: triangulate) -> p -> T2 (+ correction) -> p_arm -> T3 (arm: IK) -> q
// and replaces one part of it: HIPS the cameras, EPEC the correction, DHTune the arm. All have
// the same two verbs, Fit (from samples) and Propose (for a stereo pixel target), so the ground
// server, `vgm evaluate` and the tests treat them alike.
#pragma once

#include <Eigen/Core>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vgm/common/status.h"
#include "vgm/io/dataset.h"
#include "vgm/stereo/correction_vector.h"
#include "vgm/stereo/predicted_fiducial.h"

namespace vgm {

// A model's files by name ("left.cahvore", "fit.json") and their text.
using ModelFiles = std::map<std::string, std::string>;

struct Proposal {
  Eigen::Vector2d uv_left, uv_right;  // the designated target
  Eigen::VectorXd q;                  // the joint command
  // A model with backlash (joint's, from samples that record their approach): per joint, how far
  // the links lag the servos on the side they are driven toward (rad), and the side q assumes,
  // that of the training sample nearest the target (where the arm was driven from before, it is
  // likely to be again). Both empty otherwise.
  Eigen::VectorXd backlash_rad;
  Eigen::VectorXd approach;
  // The command for a move that ends driving each joint toward `approach` (+1, -1, 0), when the
  // plan knows it; q when it is empty or the model holds no backlash.
  Eigen::VectorXd CommandApproaching(const Eigen::VectorXd& planned) const;
  Eigen::Vector3d p_target_Rover;   // T1: the triangulated target
  Eigen::Vector3d p_command_Rover;  // T2: where the arm model is asked to go
  // Predicted (RMS) distance between where the fiducial ends and the target (mm): the
  // designation's detection noise through the cameras plus the fitted models' own uncertainty
  // (their parameter covariance at the fit), to first order, scaled by the fit's
  // cross-validation (CalibratePrediction) so that it also holds what no parameter represents.
  double predicted_residual_mm = 0;
  // Where the model expects its cameras to see the fiducial after the move (its arm's forward
  // kinematics at q, less its workspace correction), with the covariance whose trace is the
  // predicted residual squared; absent when the point does not project into both cameras.
  std::optional<PredictedFiducial> predicted;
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
  // Each training row's part of residual_after, in the same unit (its RMS is residual_after):
  // which samples the model fits well and which it does not.
  std::vector<double> sample_residuals;
  std::vector<int> downweighted;  // training rows (0-based) the robust loss discounted
  std::vector<std::string> downweighted_reasons;  // one per downweighted row: its residual
  // The residual scale (px per component) that whitened the samples and set the robust loss,
  // and why (the least-squares fits estimate it from their residuals).
  double robust_scale_px = 0;
  std::string robust_scale_source;
  // The factor the predicted residuals carry, from cross-validation (CalibratePrediction), and
  // what it was measured on.
  double prediction_scale = 1;
  std::string prediction_scale_source;
  // The share of a cross-validated miss that the nearest training row's miss shares (0: noise
  // alone, which no online correction can learn; 1 when not measured): what the online forms
  // localize and correct by (VgmAlgorithm::ProposeOnline).
  double shared_miss = 1;
  // auto only: each candidate's leave-one-out residual (mm, the paper's metric on the held-out
  // training sample), so planners know which prediction to trust.
  std::map<std::string, double> cross_validated_mm;
  std::map<std::string, double> cross_validated_se_mm;  // their standard errors
  std::string selected_by;                              // "auto" when chosen by cross-validation
};

struct FitOptions {
  double sigma_px = 0.1;  // the detector's stated 1-sigma accuracy: the least residual scale
  // Residuals beyond this many times the fit's residual scale are down-weighted (Cauchy loss)
  // and reported.
  double robust_sigmas = 5.0;
  // The residual scale (px) of the least-squares fits; 0: estimated from the residuals.
  double robust_scale_px = 0;
  // Per-sample weights of the least-squares fits (empty: all 1); the online forms use them.
  std::vector<double> weights;
  int max_iterations = 100;  // per solve; a solve that needs more is refused as unconverged
  // Cross-validation's folds start at the full fit's solution and need only its neighbourhood:
  // a few iterations, and a usable solution is enough.
  bool require_convergence = true;
  bool covariance = true;  // the parameter covariance (first-order predictions); folds skip it
  // Where the least-squares fits start (nullptr: the nominal models, which the priors pull
  // toward either way). Cross-validation starts its folds at the full fit.
  const NominalSystem* initial = nullptr;
  // Cross-validation folds that calibrate the predicted residual (0: leave it uncalibrated).
  int prediction_folds = 5;
};

class VgmAlgorithm {
 public:
  virtual ~VgmAlgorithm() = default;
  virtual std::string Name() const = 0;
  // Learns from `train` (any size from 0 upward) on top of the nominal models (FitModel),
  // then calibrates the predicted residual by cross-validation (CalibratePrediction).
  Status Fit(const NominalSystem& nominal, const std::vector<Sample>& train,
             const FitOptions& options);
  // The joint command for a stereo pixel target.
  virtual StatusOr<Proposal> Propose(const Eigen::Vector2d& uv_left,
                                     const Eigen::Vector2d& uv_right) const;
  // The online form: `online` holds the poses already executed for this target, newest last.
  // By default (HIPS, DHTune, joint) the model is refit with the samples re-weighted toward the
  // target (the paper's Section 2.1.2), and what the refit model still gets wrong at the online
  // poses corrects the command (see ProposeOnline); EPEC overrides it. With no online samples
  // it is Propose.
  virtual StatusOr<Proposal> ProposeOnline(const Eigen::Vector2d& uv_left,
                                           const Eigen::Vector2d& uv_right,
                                           const std::vector<Sample>& online) const;
  // The model in memory: its standard files by name (docs/interfaces.md §5) and fit.json. What
  // Save writes and what the ground server stores.
  ModelFiles Files() const;
  // Writes Files() into `dir`, creating it.
  Status Save(const std::string& dir) const;
  // The algorithm's own standard files (none for flight), without fit.json.
  virtual ModelFiles StandardFiles() const = 0;
  const FitReport& report() const { return report_; }
  // T1 + T2: where the arm is asked to put the fiducial for a stereo pixel target.
  virtual StatusOr<Eigen::Vector3d> CommandPoint(const Eigen::Vector2d& uv_left,
                                                 const Eigen::Vector2d& uv_right) const;
  // T3's forward kinematics: where the arm model puts the fiducial at link angles q.
  virtual Eigen::Vector3d ModelToolPosition(const Eigen::VectorXd& q) const;
  // The link angles at a sample: its reported joints less the backlash the model holds, on the
  // side the sample records it was approached from (the joints themselves without either).
  virtual Eigen::VectorXd LinkAngles(const Sample& sample) const;

 protected:
  virtual Status FitModel(const NominalSystem& nominal, const std::vector<Sample>& train,
                          const FitOptions& options) = 0;
  // Whether Fit calibrates this algorithm's predictions (auto's come from the one it chose).
  virtual bool CalibratesPrediction() const { return true; }
  // The first-order prediction (detection noise and parameter covariance) holds neither what
  // the model cannot represent nor how far the fit's own noise estimate is off; both show when
  // the fit is asked to predict samples it did not see. k-fold cross-validation over the
  // training rows: each held-out row's miss is where the fold model would command the arm for
  // the row's pixels (T1 + T2) less where its arm model puts the fiducial at the row's joints
  // (T3) -- the same two model errors a proposal's miss holds, without comparing two redundant
  // configurations through the nominal arm -- against this fit's first-order prediction there
  // (a fold's own would be a little larger: it has four fifths of the rows); the predictions
  // are scaled by sqrt(sum miss^2 / sum predicted^2).
  Status CalibratePrediction(const NominalSystem& nominal, const std::vector<Sample>& train,
                             const FitOptions& options);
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
  FitReport report_;
  double prediction_scale_ = 1;  // CalibratePrediction's factor on the first-order prediction
  // CalibratePrediction's estimate of how much of a held-out miss its nearest neighbour's miss
  // shares: the model's systematic error, which an online correction can learn (1 unmeasured).
  double shared_miss_ = 1;
  Eigen::VectorXd backlash_;  // per joint (rad); empty for a model without backlash

 private:
  std::vector<Eigen::Vector3d> pose_positions_Rover_;  // nominal FK of each training pose
  std::vector<Eigen::VectorXd> poses_;
  // Set only on ProposeOnline's local model: its kinematic-minus-visual mismatch at the target
  // estimated from the online poses, added to the command, with its covariance (m^2).
  std::optional<CorrectionVector> online_residual_;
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

// Adds to `report` the training rows whose residual (per_sample_px: the norm of each row's
// residual block, px) exceeds robust_sigmas times the fit's residual scale sigma_px: the ones
// its robust loss discounted, each with its reason (prefixed by `label`).
void ReportDownweighted(const std::vector<double>& per_sample_px, double robust_sigmas,
                        double sigma_px, const std::string& label, FitReport* report);

// The norm of a sample's residual over both cameras (px) with the fiducial at p_Rover: the
// residual block of the arm-side fits.
double StereoResidualNorm(const NominalSystem& system, const Eigen::Vector3d& p_Rover,
                          const Sample& sample);

// "0.123 px".
std::string FormatPx(double px);

// RMS over samples of the reprojection error of p_i (px, both cameras).
double RmsReprojection(const NominalSystem& system, const std::vector<Eigen::Vector3d>& points,
                       const std::vector<Sample>& samples);
// Each sample's reprojection error of p_i (px, RMS over the cameras that see it): the RMS of
// these is RmsReprojection's.
std::vector<double> SampleReprojections(const NominalSystem& system,
                                        const std::vector<Eigen::Vector3d>& points,
                                        const std::vector<Sample>& samples);

}  // namespace vgm
