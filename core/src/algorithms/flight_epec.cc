// The two algorithms that fit nothing by least squares: flight and EPEC.
#include <algorithm>
#include <cmath>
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

Status FlightAlgorithm::Fit(const NominalSystem& nominal, const std::vector<Sample>& train,
                            const FitOptions& options) {
  models_ = nominal;
  SetTrainingPoses(nominal, train, options);
  report_ = FitReport{};
  report_.algorithm = Name();
  report_.sample_count = static_cast<int>(train.size());
  report_.residual_unit = "px";
  report_.residual_before = RmsReprojection(nominal, NominalFk(nominal, train), train);
  report_.residual_after = report_.residual_before;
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

Status FlightAlgorithm::Save(const std::string& dir) const {
  VGM_RETURN_IF_ERROR(MakeDirectories(dir));
  return SaveReport(dir);
}

Status EpecAlgorithm::Fit(const NominalSystem& nominal, const std::vector<Sample>& train,
                          const FitOptions& options) {
  models_ = nominal;
  SetTrainingPoses(nominal, train, options);
  table_.clear();
  const std::vector<Eigen::Vector3d> p_kin = NominalFk(nominal, train);
  std::vector<CorrectionVector> all;
  std::vector<double> sigma_m;  // each vector's expected noise from detection (1 sigma)
  for (size_t i = 0; i < train.size(); ++i) {
    auto point = Triangulate(nominal.left, nominal.right, train[i].uv_left, train[i].uv_right,
                             options.sigma_px);
    if (!point.ok()) return point.status().WithContext("training sample " + std::to_string(i + 1));
    all.push_back({point->p_Rover, p_kin[i] - point->p_Rover, point->covariance});
    sigma_m.push_back(std::sqrt(point->covariance.trace()));
  }
  // A grossly wrong detection shows as a vector far from its neighbours' median (the field is
  // smooth): beyond robust_sigmas times its detection noise, it is left out and reported.
  report_ = FitReport{};
  constexpr size_t kNeighbours = 4;
  for (size_t i = 0; i < all.size(); ++i) {
    bool outlier = false;
    if (all.size() > kNeighbours) {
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
      outlier = (all[i].cv_Rover - median).norm() > options.robust_sigmas * sigma_m[i];
    }
    if (outlier) {
      report_.downweighted.push_back(static_cast<int>(i));
    } else {
      table_.push_back(all[i]);
    }
  }
  report_.algorithm = Name();
  report_.sample_count = static_cast<int>(train.size());
  report_.residual_unit = "mm";
  // Before: the raw visual-kinematic mismatch. After: leave-one-out, how well each vector is
  // predicted by its nearest neighbour (0 with one sample: nothing to compare).
  double before = 0, after = 0;
  for (size_t i = 0; i < table_.size(); ++i) {
    before += table_[i].cv_Rover.squaredNorm();
    double nearest = std::numeric_limits<double>::infinity();
    Eigen::Vector3d predicted = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < table_.size(); ++k) {
      const double d = (table_[k].p_vis_Rover - table_[i].p_vis_Rover).norm();
      if (k != i && d < nearest) {
        nearest = d;
        predicted = table_[k].cv_Rover;
      }
    }
    if (table_.size() > 1) after += (predicted - table_[i].cv_Rover).squaredNorm();
  }
  const double n = static_cast<double>(std::max<size_t>(table_.size(), 1));
  report_.residual_before = 1000 * std::sqrt(before / n);
  report_.residual_after = 1000 * std::sqrt(after / n);
  return Status::Ok();
}

StatusOr<Proposal> EpecAlgorithm::ProposeOnline(const Eigen::Vector2d& uv_left,
                                                const Eigen::Vector2d& uv_right,
                                                const std::vector<Sample>& online) const {
  if (online.empty()) return Propose(uv_left, uv_right);
  const Sample& newest = online.back();
  VGM_ASSIGN_OR_RETURN(const StereoPoint seen, Triangulate(nominal_.left, nominal_.right,
                                                           newest.uv_left, newest.uv_right, 0.0));
  VGM_ASSIGN_OR_RETURN(const StereoPoint noise,
                       Triangulate(nominal_.left, nominal_.right, newest.uv_left, newest.uv_right,
                                   options_.sigma_px));
  // A copy whose correction is the online vector (for epec-interp too: the vector measured at
  // the target replaces any interpolation).
  EpecAlgorithm local = *this;
  local.online_cv_ = CorrectionVector{
      seen.p_Rover, DhChain(nominal_.arm).ToolPosition(newest.q) - seen.p_Rover, noise.covariance};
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

Status EpecAlgorithm::Save(const std::string& dir) const {
  VGM_RETURN_IF_ERROR(MakeDirectories(dir));
  std::string text = FormatCsvHeader({"x", "y", "z", "dx", "dy", "dz"}) + "\n";
  for (const CorrectionVector& entry : table_) {
    const double row[6] = {entry.p_vis_Rover.x(), entry.p_vis_Rover.y(), entry.p_vis_Rover.z(),
                           entry.cv_Rover.x(),    entry.cv_Rover.y(),    entry.cv_Rover.z()};
    text += FormatCsvRow(row, 6);
  }
  VGM_RETURN_IF_ERROR(WriteTextFile(dir + "/epec.csv", text));
  return SaveReport(dir);
}

}  // namespace vgm
