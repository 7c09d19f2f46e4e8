// The two algorithms that fit nothing by least squares: flight and EPEC.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "vgm/algorithms/epec.h"
#include "vgm/algorithms/flight.h"
#include "vgm/camera/model_io.h"
#include "vgm/io/csv.h"
#include "vgm/io/text.h"
#include "vgm/stereo/triangulate.h"

namespace vgm {
namespace {

std::vector<Eigen::Vector3d> NominalFk(const NominalSystem& nominal,
                                       const std::vector<Sample>& train) {
  const DhChain chain(nominal.arm);
  std::vector<Eigen::Vector3d> out;
  for (const Sample& s : train) out.push_back(chain.ToolPosition(s.q));
  return out;
}

}  // namespace

Status FlightAlgorithm::FitModel(const NominalSystem& nominal, const std::vector<Sample>& train,
                                 const FitOptions& options) {
  models_ = nominal;
  SetTrainingPoses(nominal, train, options);
  report_ = FitReport{};
  report_.algorithm = Name();
  report_.sample_count = static_cast<int>(train.size());
  report_.residual_unit = "px";
  const std::vector<Eigen::Vector3d> p_nominal = NominalFk(nominal, train);
  report_.residual_before = RmsReprojection(nominal, p_nominal, train);
  report_.residual_after = report_.residual_before;
  report_.sample_residuals = SampleReprojections(nominal, p_nominal, train);
  // The flight standard's error is its models' mismatch, and the training samples measure it:
  // the RMS of |P_kin - P_vis| (EPEC's raw correction vectors).
  double sum = 0;
  int count = 0;
  const std::vector<Eigen::Vector3d> p_kin = NominalFk(nominal, train);
  for (size_t i = 0; i < train.size(); ++i) {
    auto point = Triangulate(nominal.left, nominal.right, train[i].uv_left, train[i].uv_right, 0.0);
    if (!point.ok()) continue;
    sum += (p_kin[i] - point->p_Rover).squaredNorm();
    ++count;
  }
  mismatch_m_ = count ? std::sqrt(sum / count) : 0.0;
  return Status::Ok();
}

Eigen::Matrix3d FlightAlgorithm::ModelCovariance(const Proposal& /*proposal*/) const {
  return (mismatch_m_ * mismatch_m_ / 3.0) * Eigen::Matrix3d::Identity();
}

ModelFiles FlightAlgorithm::StandardFiles() const { return {}; }

Status EpecAlgorithm::FitModel(const NominalSystem& nominal, const std::vector<Sample>& train,
                               const FitOptions& options) {
  models_ = nominal;
  SetTrainingPoses(nominal, train, options);
  table_.clear();
  measured_.clear();
  const std::vector<Eigen::Vector3d> p_kin = NominalFk(nominal, train);
  std::vector<CorrectionVector> all;
  std::vector<double> sigma_m;  // each vector's expected noise from detection (1 sigma)
  for (size_t i = 0; i < train.size(); ++i) {
    auto cv = MeasureCorrectionVector(nominal, p_kin[i], train[i].uv_left, train[i].uv_right,
                                      options.sigma_px);
    if (!cv.ok()) return cv.status().WithContext("training sample " + std::to_string(i + 1));
    all.push_back(*cv);
    sigma_m.push_back(std::sqrt(cv->covariance.trace()));
  }
  // A grossly wrong detection shows as a vector far from its neighbours' median (the field is
  // smooth). How far is far: robust_sigmas times the larger of the vector's detection noise and
  // the typical distance from the neighbours' median across the table (how much the field
  // itself varies between samples); such a vector is left out and reported.
  report_ = FitReport{};
  constexpr size_t kNeighbours = 4;
  std::vector<double> deviation_m(all.size(), 0.0);
  if (all.size() > kNeighbours) {
    for (size_t i = 0; i < all.size(); ++i) {
      std::vector<std::pair<double, size_t>> near;
      for (size_t k = 0; k < all.size(); ++k) {
        if (k != i) near.emplace_back((all[k].p_vis_Rover - all[i].p_vis_Rover).norm(), k);
      }
      std::partial_sort(near.begin(), near.begin() + kNeighbours, near.end());
      Eigen::Vector3d median;
      for (int axis = 0; axis < 3; ++axis) {
        std::vector<double> values;
        for (size_t j = 0; j < kNeighbours; ++j)
          values.push_back(all[near[j].second].cv_Rover[axis]);
        std::sort(values.begin(), values.end());
        median[axis] = 0.5 * (values[1] + values[2]);
      }
      deviation_m[i] = (all[i].cv_Rover - median).norm();
    }
  }
  // The RMS length of a 3-D Gaussian deviation is 1.126 times its median length.
  std::vector<double> sorted = deviation_m;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2),
                   sorted.end());
  const double field_m = sorted.empty() ? 0.0 : 1.126 * sorted[sorted.size() / 2];
  std::vector<size_t> table_rows;  // the training row of each table entry
  std::vector<bool> kept(all.size(), false);
  for (size_t i = 0; i < all.size(); ++i) {
    const double scale_m = std::max(sigma_m[i], field_m);
    if (deviation_m[i] > options.robust_sigmas * scale_m) {
      report_.downweighted.push_back(static_cast<int>(i));
      char text[160];
      std::snprintf(text, sizeof(text),
                    "row %zu: %.3f mm from its %zu neighbours' median > %g x %.3f mm (%s)", i,
                    1000 * deviation_m[i], kNeighbours, options.robust_sigmas, 1000 * scale_m,
                    scale_m > sigma_m[i] ? "the table's typical deviation" : "its detection noise");
      report_.downweighted_reasons.push_back(text);
    } else {
      table_.push_back(all[i]);
      table_rows.push_back(i);
      kept[i] = true;
    }
  }
  report_.algorithm = Name();
  report_.sample_count = static_cast<int>(train.size());
  report_.residual_unit = "mm";
  // Before: the raw visual-kinematic mismatch. After: leave-one-out, how well each vector is
  // predicted by its nearest other kept one (0 with one sample: nothing to compare); a row left
  // out of the table is predicted by its nearest kept vector, as a target would be.
  double before = 0, after = 0;
  for (size_t i = 0; i < all.size(); ++i) {
    double nearest = std::numeric_limits<double>::infinity();
    Eigen::Vector3d predicted = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < table_.size(); ++k) {
      const double d = (table_[k].p_vis_Rover - all[i].p_vis_Rover).norm();
      if (table_rows[k] != i && d < nearest) {
        nearest = d;
        predicted = table_[k].cv_Rover;
      }
    }
    const bool compared = std::isfinite(nearest);
    if (kept[i]) {
      before += all[i].cv_Rover.squaredNorm();
      if (compared) after += (predicted - all[i].cv_Rover).squaredNorm();
    }
    report_.sample_residuals.push_back(compared ? 1000 * (predicted - all[i].cv_Rover).norm()
                                                : 0.0);
  }
  measured_ = std::move(all);
  const double n = static_cast<double>(std::max<size_t>(table_.size(), 1));
  report_.residual_before = 1000 * std::sqrt(before / n);
  report_.residual_after = 1000 * std::sqrt(after / n);
  return Status::Ok();
}

StatusOr<Proposal> EpecAlgorithm::ProposeOnline(const Eigen::Vector2d& uv_left,
                                                const Eigen::Vector2d& uv_right,
                                                const std::vector<Sample>& online) const {
  if (online.empty()) return Propose(uv_left, uv_right);
  // The static correction at the target (the table's, with its leave-one-out uncertainty) is
  // the prior; every online vector, measured at (nearly) the target, is one more measurement
  // of the same correction with its detection noise. Their information-weighted combination
  // (a Kalman update) is never worse than the static correction in expectation, and unlike the
  // newest vector alone it does not carry one execution's errors (backlash from the side the
  // last move came from, a trajectory error) into the next command, nor alternate between two.
  VGM_ASSIGN_OR_RETURN(const StereoPoint target, Triangulate(models_.left, models_.right, uv_left,
                                                             uv_right, options_.sigma_px));
  Proposal at_target;
  at_target.p_target_Rover = target.p_Rover;
  const Eigen::Matrix3d prior_covariance = ModelCovariance(at_target);
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
  Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
  // With fewer than two vectors the table's leave-one-out residual is unknown: no prior.
  if (table_.size() >= 2 && prior_covariance.determinant() > 0) {
    information = prior_covariance.inverse();
    weighted = information * Correction(target.p_Rover);
  }
  const DhChain chain(nominal_.arm);
  Eigen::Vector3d p_vis = Eigen::Vector3d::Zero();
  for (const Sample& s : online) {
    VGM_ASSIGN_OR_RETURN(
        const StereoPoint seen,
        Triangulate(nominal_.left, nominal_.right, s.uv_left, s.uv_right, options_.sigma_px));
    const Eigen::Matrix3d w = seen.covariance.inverse();
    information += w;
    weighted += w * (chain.ToolPosition(s.q) - seen.p_Rover);
    p_vis += seen.p_Rover / static_cast<double>(online.size());
  }
  const Eigen::Matrix3d covariance = information.inverse();
  // A copy whose correction is the combined one (for epec-interp too).
  EpecAlgorithm local = *this;
  local.online_cv_ = CorrectionVector{p_vis, covariance * weighted, covariance};
  local.prediction_scale_ = 1;  // calibrated for the table, not for vectors at the target
  return local.Propose(uv_left, uv_right);
}

const CorrectionVector* EpecAlgorithm::Nearest(const Eigen::Vector3d& p_Rover) const {
  if (online_cv_) return &*online_cv_;
  const CorrectionVector* best = nullptr;
  double nearest = std::numeric_limits<double>::infinity();
  for (const CorrectionVector& entry : table_) {
    const double d = (entry.p_vis_Rover - p_Rover).norm();
    if (d < nearest) {
      nearest = d;
      best = &entry;
    }
  }
  return best;
}

Eigen::Vector3d EpecAlgorithm::Correction(const Eigen::Vector3d& p_target_Rover) const {
  const CorrectionVector* entry = Nearest(p_target_Rover);
  return entry ? entry->cv_Rover : Eigen::Vector3d::Zero();
}

Eigen::Matrix3d EpecAlgorithm::ModelCovariance(const Proposal& proposal) const {
  const CorrectionVector* entry = Nearest(proposal.p_target_Rover);
  if (entry == nullptr) return Eigen::Matrix3d::Zero();
  if (online_cv_) return entry->covariance;
  // How well a vector predicts its neighbours (the fit's leave-one-out residual, isotropic)
  // plus the vector's own detection noise.
  const double loo_m = report_.residual_after / 1000.0;
  return entry->covariance + (loo_m * loo_m / 3.0) * Eigen::Matrix3d::Identity();
}

ModelFiles EpecAlgorithm::StandardFiles() const {
  std::string text = FormatCsvHeader({"x", "y", "z", "dx", "dy", "dz"}) + "\n";
  for (const CorrectionVector& entry : table_) {
    const double row[6] = {entry.p_vis_Rover.x(), entry.p_vis_Rover.y(), entry.p_vis_Rover.z(),
                           entry.cv_Rover.x(),    entry.cv_Rover.y(),    entry.cv_Rover.z()};
    text += FormatCsvRow(row, 6);
  }
  return {{"epec.csv", text}};
}

}  // namespace vgm
