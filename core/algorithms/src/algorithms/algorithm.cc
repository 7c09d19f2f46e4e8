#include "vgm/algorithms/algorithm.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>

#include "vgm/algorithms/auto_select.h"
#include "vgm/algorithms/baseline.h"
#include "vgm/algorithms/dhtune.h"
#include "vgm/algorithms/epec.h"
#include "vgm/algorithms/epec_interp.h"
#include "vgm/algorithms/flight.h"
#include "vgm/algorithms/hips.h"
#include "vgm/algorithms/joint.h"
#include "vgm/camera/projection.h"
#include "vgm/io/text.h"
#include "vgm/stereo/triangulate.h"

namespace vgm {
namespace {
constexpr size_t kReferencePoses = 4;  // 4 points span an affine neighbourhood in 3D

// How much of each miss its nearest neighbour's miss shares: sum_i e_i . e_nn(i) / sum_i |e_i|^2,
// between 0 and 1 (a negative correlation shares nothing). A model that holds the errors leaves
// independent noise (near 0); one that cannot leaves an error that varies smoothly over the
// workspace (toward 1). Rows without a miss (nullopt) take no part.
double SharedMissShare(const std::vector<Eigen::Vector3d>& positions,
                       const std::vector<std::optional<Eigen::Vector3d>>& misses) {
  double shared = 0, total = 0;
  for (size_t i = 0; i < misses.size(); ++i) {
    if (!misses[i]) continue;
    std::optional<size_t> nearest;
    for (size_t j = 0; j < misses.size(); ++j) {
      if (j == i || !misses[j]) continue;
      if (!nearest || (positions[j] - positions[i]).squaredNorm() <
                          (positions[*nearest] - positions[i]).squaredNorm()) {
        nearest = j;
      }
    }
    if (!nearest) continue;
    shared += misses[i]->dot(*misses[*nearest]);
    total += misses[i]->squaredNorm();
  }
  return total > 0 ? std::clamp(shared / total, 0.0, 1.0) : 1.0;
}
}  // namespace

void VgmAlgorithm::SetTrainingPoses(const NominalSystem& nominal, const std::vector<Sample>& train,
                                    const FitOptions& options) {
  nominal_ = nominal;
  train_ = train;
  options_ = options;
  detection_sigma_px_ = options.sigma_px;
  const DhChain chain(nominal.arm);
  pose_positions_Rover_.clear();
  poses_.clear();
  for (const Sample& s : train) {
    pose_positions_Rover_.push_back(chain.ToolPosition(s.q));
    poses_.push_back(s.q);
  }
}

Eigen::VectorXd ReferencePose(const std::vector<Eigen::Vector3d>& positions_Rover,
                              const std::vector<Eigen::VectorXd>& poses,
                              const Eigen::Vector3d& p_Rover, const Eigen::VectorXd& fallback) {
  if (poses.empty()) return fallback;
  std::vector<std::pair<double, size_t>> by_distance;
  for (size_t i = 0; i < poses.size(); ++i) {
    by_distance.emplace_back((positions_Rover[i] - p_Rover).norm(), i);
  }
  const size_t k = std::min<size_t>(kReferencePoses, by_distance.size());
  std::partial_sort(by_distance.begin(), by_distance.begin() + static_cast<long>(k),
                    by_distance.end());
  // Inverse-distance blend: within the limits, since each pose is and the limits are intervals.
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(fallback.size());
  double total = 0;
  for (size_t j = 0; j < k; ++j) {
    const double w = 1.0 / std::max(by_distance[j].first, 1e-6);
    sum += w * poses[by_distance[j].second];
    total += w;
  }
  return sum / total;
}

Status VgmAlgorithm::Fit(const NominalSystem& nominal, const std::vector<Sample>& train,
                         const FitOptions& options) {
  prediction_scale_ = 1;
  VGM_RETURN_IF_ERROR(FitModel(nominal, train, options));
  if (!CalibratesPrediction()) return Status::Ok();
  return CalibratePrediction(nominal, train, options);
}

Status VgmAlgorithm::CalibratePrediction(const NominalSystem& nominal,
                                         const std::vector<Sample>& train,
                                         const FitOptions& options) {
  prediction_scale_ = 1;
  report_.prediction_scale = 1;
  shared_miss_ = 1;
  report_.shared_miss = 1;
  constexpr size_t kLeastRows = 5;  // fewer cannot tell a miss from the noise of its estimate
  if (options.prediction_folds < 2 || train.size() < kLeastRows) {
    report_.prediction_scale_source = options.prediction_folds < 2
                                          ? "not calibrated (no cross-validation asked for)"
                                          : "not calibrated (" + std::to_string(train.size()) +
                                                " training rows, fewer than " +
                                                std::to_string(kLeastRows) + ")";
    return Status::Ok();
  }
  const size_t folds =
      std::min<size_t>(static_cast<size_t>(options.prediction_folds), train.size());
  std::vector<std::optional<Eigen::Vector3d>> miss_mm(train.size());  // nullopt: not measured
  for (size_t fold = 0; fold < folds; ++fold) {
    // Rows fold, fold + folds, ... are held out: the order interleaves any sweep's structure.
    std::vector<Sample> rest;
    FitOptions rest_options = options;
    rest_options.weights.clear();
    rest_options.prediction_folds = 0;
    // Folds differ from the full fit by a fifth of the rows: they start at its solution, use
    // its residual scale, and need neither a converged polish nor a covariance.
    rest_options.initial = &models_;
    rest_options.robust_scale_px = report_.robust_scale_px;
    rest_options.max_iterations = 3;
    rest_options.require_convergence = false;
    rest_options.covariance = false;
    for (size_t i = 0; i < train.size(); ++i) {
      if (i % folds == fold) continue;
      rest.push_back(train[i]);
      if (i < options.weights.size()) rest_options.weights.push_back(options.weights[i]);
    }
    VGM_ASSIGN_OR_RETURN(std::unique_ptr<VgmAlgorithm> model, MakeAlgorithm(Name()));
    VGM_RETURN_IF_ERROR(model->Fit(nominal, rest, rest_options)
                            .WithContext("cross-validation fold " + std::to_string(fold + 1)));
    for (size_t i = fold; i < train.size(); i += folds) {
      const auto command = model->CommandPoint(train[i].uv_left, train[i].uv_right);
      if (command.ok())
        miss_mm[i] = 1000 * (*command - model->ModelToolPosition(model->LinkAngles(train[i])));
    }
  }
  double miss_sq = 0, predicted_sq = 0;
  int rows = 0;
  for (size_t i = 0; i < train.size(); ++i) {
    if (!miss_mm[i]) continue;
    const auto proposal = Propose(train[i].uv_left, train[i].uv_right);
    if (!proposal.ok()) continue;  // out of reach or view: no prediction to compare
    miss_sq += miss_mm[i]->squaredNorm();
    predicted_sq += proposal->predicted_residual_mm * proposal->predicted_residual_mm;
    ++rows;
  }
  if (rows < static_cast<int>(kLeastRows) || predicted_sq <= 0) {
    report_.prediction_scale_source =
        "not calibrated (" + std::to_string(rows) + " held-out rows could be proposed)";
    return Status::Ok();
  }
  prediction_scale_ = std::sqrt(miss_sq / predicted_sq);
  report_.prediction_scale = prediction_scale_;
  shared_miss_ = SharedMissShare(pose_positions_Rover_, miss_mm);
  report_.shared_miss = shared_miss_;
  report_.prediction_scale_source = std::to_string(folds) + "-fold cross-validation over " +
                                    std::to_string(rows) + " training rows";
  return Status::Ok();
}

StatusOr<Eigen::Vector3d> VgmAlgorithm::CommandPoint(const Eigen::Vector2d& uv_left,
                                                     const Eigen::Vector2d& uv_right) const {
  VGM_ASSIGN_OR_RETURN(const StereoPoint point,
                       Triangulate(models_.left, models_.right, uv_left, uv_right, 0.0));
  return Eigen::Vector3d(point.p_Rover + Correction(point.p_Rover));
}

StatusOr<Proposal> VgmAlgorithm::Propose(const Eigen::Vector2d& uv_left,
                                         const Eigen::Vector2d& uv_right) const {
  Proposal out;
  out.uv_left = uv_left;
  out.uv_right = uv_right;
  VGM_ASSIGN_OR_RETURN(const StereoPoint point, Triangulate(models_.left, models_.right, uv_left,
                                                            uv_right, detection_sigma_px_));
  out.p_target_Rover = point.p_Rover;
  const Eigen::Vector3d online =
      online_residual_ ? online_residual_->cv_Rover : Eigen::Vector3d::Zero();
  out.p_command_Rover = point.p_Rover + Correction(point.p_Rover) + online;
  const DhChain chain(models_.arm);
  const Eigen::VectorXd reference =
      ReferencePose(pose_positions_Rover_, poses_, out.p_command_Rover, chain.MidRange());
  VGM_ASSIGN_OR_RETURN(const Eigen::VectorXd q_link, SolveArm(out.p_command_Rover, reference));
  out.q = q_link;
  if (backlash_.size() == q_link.size()) {
    // The side the nearest training sample was approached from.
    const auto nearest =
        std::min_element(pose_positions_Rover_.begin(), pose_positions_Rover_.end(),
                         [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
                           return (a - out.p_command_Rover).squaredNorm() <
                                  (b - out.p_command_Rover).squaredNorm();
                         }) -
        pose_positions_Rover_.begin();
    if (static_cast<size_t>(nearest) < train_.size() &&
        train_[static_cast<size_t>(nearest)].approach.size() == q_link.size()) {
      out.backlash_rad = backlash_;
      out.approach = train_[static_cast<size_t>(nearest)].approach;
      out.q = q_link + backlash_.cwiseProduct(out.approach);
    }
  }
  // Online, what is left of the model's error is the residual estimate's uncertainty.
  const double s2 = prediction_scale_ * prediction_scale_;
  const Eigen::Matrix3d covariance =
      online_residual_ ? Eigen::Matrix3d(s2 * point.covariance + online_residual_->covariance)
                       : Eigen::Matrix3d(s2 * (point.covariance + ModelCovariance(out)));
  out.predicted_residual_mm = 1000 * std::sqrt(std::max(covariance.trace(), 0.0));
  const Eigen::Vector3d p_seen_Rover =
      ModelToolPosition(q_link) - Correction(point.p_Rover) - online;
  if (auto predicted = PredictFiducial(models_.left, models_.right, p_seen_Rover, covariance);
      predicted.ok()) {
    out.predicted = *predicted;
  }
  return out;
}

Eigen::Vector3d VgmAlgorithm::ModelToolPosition(const Eigen::VectorXd& q) const {
  return DhChain(models_.arm).ToolPosition(q);
}

Eigen::VectorXd VgmAlgorithm::LinkAngles(const Sample& sample) const {
  if (backlash_.size() != sample.q.size() || sample.approach.size() != sample.q.size()) {
    return sample.q;
  }
  return sample.q - backlash_.cwiseProduct(sample.approach);
}

Eigen::VectorXd Proposal::CommandApproaching(const Eigen::VectorXd& planned) const {
  if (backlash_rad.size() != q.size() || planned.size() != q.size()) return q;
  return q + backlash_rad.cwiseProduct(planned - approach);
}

StatusOr<Eigen::VectorXd> VgmAlgorithm::SolveArm(const Eigen::Vector3d& p_Rover,
                                                 const Eigen::VectorXd& reference) const {
  VGM_ASSIGN_OR_RETURN(const IkSolution solution,
                       DhChain(models_.arm).SolvePosition(p_Rover, reference));
  return solution.q;
}

StatusOr<Proposal> VgmAlgorithm::ProposeOnline(const Eigen::Vector2d& uv_left,
                                               const Eigen::Vector2d& uv_right,
                                               const std::vector<Sample>& online) const {
  if (online.empty()) return Propose(uv_left, uv_right);
  // What the model gets wrong near the target is what online samples can teach it: the share
  // of its miss that neighbours share (shared_miss_, r). With r = 1 the training samples are
  // weighted by a Gaussian of their distance from the target (length: half the training set's
  // RMS spread) and the online samples together as much as all of those; with r = 0 (the model
  // holds the errors and leaves noise) a local refit would only discard data, and the online
  // samples are training rows like the others. Between, the weights blend.
  const double r = shared_miss_;
  VGM_ASSIGN_OR_RETURN(const StereoPoint target,
                       Triangulate(nominal_.left, nominal_.right, uv_left, uv_right, 0.0));
  const std::vector<Eigen::Vector3d>& points = pose_positions_Rover_;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : points) centre += p;
  double spread = 0;
  if (!points.empty()) {
    centre /= static_cast<double>(points.size());
    for (const auto& p : points) spread += (p - centre).squaredNorm();
    spread = std::sqrt(spread / static_cast<double>(points.size()));
  }
  const double length = std::max(0.5 * spread, 1e-3);
  std::vector<Sample> samples = train_;
  FitOptions options = options_;
  options.weights.clear();
  double total = 0;
  for (const auto& p : points) {
    const double d = (p - target.p_Rover).norm();
    options.weights.push_back(r * std::exp(-0.5 * d * d / (length * length)) + (1 - r));
    total += options.weights.back();
  }
  const double online_weight =
      r * std::max(total, 1.0) / static_cast<double>(online.size()) + (1 - r);
  for (const Sample& s : online) {
    samples.push_back(s);
    options.weights.push_back(online_weight);
  }
  // The local fit keeps the static fit's calibration: its few online rows cannot measure one.
  options.prediction_folds = 0;
  VGM_ASSIGN_OR_RETURN(std::unique_ptr<VgmAlgorithm> local, MakeAlgorithm(Name()));
  VGM_RETURN_IF_ERROR(local->Fit(nominal_, samples, options));
  local->prediction_scale_ = prediction_scale_;
  local->shared_miss_ = shared_miss_;

  // A model that cannot hold the errors (HIPS's cameras against an arm's) still misses at the
  // online poses after the refit, and would miss the target by as much: the paper's reason
  // online HIPS converges is that end-effector and target, seen through the same models, carry
  // the same error. So the refit model's kinematic-minus-visual mismatch at the online poses
  // is a measurement (detection noise) of its error at the target, and the error the model
  // predicts for itself there is the prior (zero mean): their Kalman combination corrects the
  // command, as much as the data show and no more (no correction where the model fits).
  VGM_ASSIGN_OR_RETURN(const StereoPoint at_target,
                       Triangulate(local->models_.left, local->models_.right, uv_left, uv_right,
                                   local->detection_sigma_px_));
  VGM_ASSIGN_OR_RETURN(const Proposal refit, local->Propose(uv_left, uv_right));
  // The prior: the share r of the miss the refit model predicts for itself (calibrated by
  // cross-validation) that is its own error, not the designation's noise.
  const double s2 = prediction_scale_ * prediction_scale_;
  const Eigen::Matrix3d prior = r * s2 * (at_target.covariance + local->ModelCovariance(refit));
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
  Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
  for (const Sample& s : online) {
    VGM_ASSIGN_OR_RETURN(const StereoPoint seen,
                         Triangulate(local->models_.left, local->models_.right, s.uv_left,
                                     s.uv_right, local->detection_sigma_px_));
    const Eigen::Vector3d mismatch = local->ModelToolPosition(local->LinkAngles(s)) -
                                     local->Correction(seen.p_Rover) - seen.p_Rover;
    const Eigen::Matrix3d w = seen.covariance.inverse();
    information += w;
    weighted += w * mismatch;
  }
  // The online poses' mean mismatch's detection noise, calibrated as the prediction is.
  const Eigen::Matrix3d noise = s2 * information.inverse();
  const Eigen::Matrix3d gain = prior * (prior + noise).inverse();
  local->online_residual_ = CorrectionVector{
      at_target.p_Rover, gain * (information.inverse() * weighted), prior - gain * prior};
  return local->Propose(uv_left, uv_right);
}

ModelFiles VgmAlgorithm::Files() const {
  ModelFiles files = StandardFiles();
  nlohmann::json j;
  j["algorithm"] = report_.algorithm;
  j["sample_count"] = report_.sample_count;
  j["residual_unit"] = report_.residual_unit;
  j["residual_before"] = report_.residual_before;
  j["residual_after"] = report_.residual_after;
  j["sample_residuals"] = report_.sample_residuals;
  j["downweighted_samples"] = report_.downweighted;
  j["downweighted_reasons"] = report_.downweighted_reasons;
  if (report_.robust_scale_px > 0) {
    j["robust_scale_px"] = report_.robust_scale_px;
    j["robust_scale_source"] = report_.robust_scale_source;
  }
  j["prediction_scale"] = report_.prediction_scale;
  j["prediction_scale_source"] = report_.prediction_scale_source;
  j["shared_miss"] = report_.shared_miss;
  if (!report_.selected_by.empty()) {
    j["selected_by"] = report_.selected_by;
    j["cross_validated_mm"] = report_.cross_validated_mm;
    j["cross_validated_se_mm"] = report_.cross_validated_se_mm;
  }
  files["fit.json"] = j.dump(2) + "\n";
  return files;
}

Status VgmAlgorithm::Save(const std::string& dir) const {
  VGM_RETURN_IF_ERROR(MakeDirectories(dir));
  for (const auto& [name, text] : Files())
    VGM_RETURN_IF_ERROR(WriteTextFile(dir + "/" + name, text));
  return Status::Ok();
}

double RmsReprojection(const NominalSystem& system, const std::vector<Eigen::Vector3d>& points,
                       const std::vector<Sample>& samples) {
  double sum = 0;
  int count = 0;
  for (size_t i = 0; i < samples.size(); ++i) {
    for (const auto& [camera, uv] : {std::pair{&system.left, samples[i].uv_left},
                                     std::pair{&system.right, samples[i].uv_right}}) {
      const auto projected = ProjectToPixel(*camera, points[i]);
      if (!projected.ok()) continue;
      sum += (*projected - uv).squaredNorm();
      ++count;
    }
  }
  return count ? std::sqrt(sum / count) : 0.0;
}

std::vector<double> SampleReprojections(const NominalSystem& system,
                                        const std::vector<Eigen::Vector3d>& points,
                                        const std::vector<Sample>& samples) {
  std::vector<double> out;
  for (size_t i = 0; i < samples.size(); ++i) {
    out.push_back(RmsReprojection(system, {points[i]}, {samples[i]}));
  }
  return out;
}

double StereoResidualNorm(const NominalSystem& system, const Eigen::Vector3d& p_Rover,
                          const Sample& sample) {
  return std::sqrt(2.0) * RmsReprojection(system, {p_Rover}, {sample});
}

std::string FormatPx(double px) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.3f px", px);
  return text;
}

void ReportDownweighted(const std::vector<double>& per_sample_px, double robust_sigmas,
                        double sigma_px, const std::string& label, FitReport* report) {
  report->robust_scale_px = sigma_px;
  const double limit = robust_sigmas * sigma_px;
  for (size_t i = 0; i < per_sample_px.size(); ++i) {
    if (per_sample_px[i] <= limit) continue;
    const int row = static_cast<int>(i);
    auto& rows = report->downweighted;
    if (std::find(rows.begin(), rows.end(), row) == rows.end()) {
      rows.insert(std::upper_bound(rows.begin(), rows.end(), row), row);
    }
    char text[160];
    std::snprintf(text, sizeof(text),
                  "row %zu: %sresidual %.3f px > %g x the residual scale %.3f px", i, label.c_str(),
                  per_sample_px[i], robust_sigmas, sigma_px);
    report->downweighted_reasons.push_back(text);
  }
}

const std::vector<std::string>& PaperAlgorithms() {
  static const std::vector<std::string> names = {"flight", "hips", "epec", "dhtune"};
  return names;
}

const std::vector<std::string>& CandidateAlgorithms() {
  static const std::vector<std::string> names = {"flight", "epec",        "dhtune",
                                                 "hips",   "epec-interp", "joint"};
  return names;
}

StatusOr<std::unique_ptr<VgmAlgorithm>> MakeAlgorithm(const std::string& name) {
  if (name == "flight") return std::unique_ptr<VgmAlgorithm>(new FlightAlgorithm());
  if (name == "epec") return std::unique_ptr<VgmAlgorithm>(new EpecAlgorithm());
  if (name == "hips") return std::unique_ptr<VgmAlgorithm>(new HipsAlgorithm());
  if (name == "dhtune") return std::unique_ptr<VgmAlgorithm>(new DhTuneAlgorithm());
  if (name == "epec-interp") return std::unique_ptr<VgmAlgorithm>(new EpecInterpAlgorithm());
  if (name == "joint") return std::unique_ptr<VgmAlgorithm>(new JointAlgorithm());
  if (name == "auto") return std::unique_ptr<VgmAlgorithm>(new AutoAlgorithm());
  if (name == "hips-plain") return std::unique_ptr<VgmAlgorithm>(new PlainHipsAlgorithm());
  if (name == "dhtune-plain") return std::unique_ptr<VgmAlgorithm>(new PlainDhTuneAlgorithm());
  return InvalidInput("unknown algorithm '" + name +
                      "' (flight, hips, epec, dhtune, epec-interp, joint, auto; for comparison "
                      "hips-plain, dhtune-plain)");
}

}  // namespace vgm
