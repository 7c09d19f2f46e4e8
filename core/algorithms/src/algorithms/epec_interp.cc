#include "vgm/algorithms/epec_interp.h"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <cmath>
#include <limits>

namespace vgm {
namespace {

Eigen::MatrixXd Kernel(const std::vector<CorrectionVector>& table, double length_scale) {
  const int n = static_cast<int>(table.size());
  Eigen::MatrixXd k(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const double d2 = (table[i].p_vis_Rover - table[j].p_vis_Rover).squaredNorm();
      k(i, j) = std::exp(-0.5 * d2 / (length_scale * length_scale));
    }
  }
  return k;
}

}  // namespace

Status EpecInterpAlgorithm::FitModel(const NominalSystem& nominal, const std::vector<Sample>& train,
                                     const FitOptions& options) {
  VGM_RETURN_IF_ERROR(EpecAlgorithm::FitModel(nominal, train, options));
  report_.algorithm = Name();
  const std::vector<CorrectionVector>& t = table();
  const int n = static_cast<int>(t.size());
  trend_.setZero();
  weights_.resize(0, 3);
  if (n == 0) return Status::Ok();
  centre_.setZero();
  for (const auto& e : t) centre_ += e.p_vis_Rover;
  centre_ /= n;
  // The affine trend where it is determined (4 points span an affine map), else the mean.
  Eigen::MatrixXd design(n, 4);
  Eigen::MatrixX3d values(n, 3);
  for (int i = 0; i < n; ++i) {
    design.row(i) << (t[i].p_vis_Rover - centre_).transpose(), 1.0;
    values.row(i) = t[i].cv_Rover.transpose();
  }
  if (n >= 8) {
    trend_ = design.colPivHouseholderQr().solve(values).transpose();
  } else {
    trend_.col(3) = values.colwise().mean().transpose();
  }
  Eigen::MatrixX3d rest(n, 3);
  for (int i = 0; i < n; ++i) {
    rest.row(i) = values.row(i) - (trend_ * design.row(i).transpose()).transpose();
  }
  if (n < 3) return Status::Ok();
  // The data's spread sets the candidate length scales.
  double spread = 0;
  for (const auto& e : t) spread = std::max(spread, (e.p_vis_Rover - centre_).norm());
  double best = std::numeric_limits<double>::infinity();
  for (double fraction : {0.05, 0.1, 0.2, 0.35, 0.5, 0.75, 1.0, 1.5, 2.5}) {
    for (double ridge : {1e-4, 1e-3, 1e-2, 1e-1, 1.0}) {
      const double length = fraction * spread;
      Eigen::MatrixXd k = Kernel(t, length);
      k.diagonal().array() += ridge;
      const Eigen::LLT<Eigen::MatrixXd> llt(k);
      if (llt.info() != Eigen::Success) continue;
      const Eigen::MatrixXd inverse = llt.solve(Eigen::MatrixXd::Identity(n, n));
      const Eigen::MatrixX3d alpha = inverse * rest;
      // Leave-one-out residuals of kernel ridge regression in closed form: alpha_i / inv_ii.
      double loo = 0;
      std::vector<double> each;
      for (int i = 0; i < n; ++i) {
        each.push_back(1000 * (alpha.row(i) / inverse(i, i)).norm());
        loo += (alpha.row(i) / inverse(i, i)).squaredNorm();
      }
      if (loo < best) {
        best = loo;
        report_.sample_residuals = std::move(each);
        length_scale_ = length;
        ridge_ = ridge;
        weights_ = alpha;
      }
    }
  }
  report_.residual_after = 1000 * std::sqrt(best / n);  // leave-one-out, as EPEC reports it
  // The rows EPEC left out of the table were not fit: their residual is the model's prediction.
  if (!std::isfinite(best)) return Status::Ok();  // no kernel fit: EPEC's residuals stand
  for (int row : report_.downweighted) {
    const CorrectionVector& cv = measured()[static_cast<size_t>(row)];
    report_.sample_residuals.insert(report_.sample_residuals.begin() + row,
                                    1000 * (Correction(cv.p_vis_Rover) - cv.cv_Rover).norm());
  }
  return Status::Ok();
}

Eigen::Vector3d EpecInterpAlgorithm::Correction(const Eigen::Vector3d& p_target_Rover) const {
  Eigen::Vector4d x;
  x << p_target_Rover - centre_, 1.0;
  Eigen::Vector3d cv = trend_ * x;
  const std::vector<CorrectionVector>& t = table();
  for (int i = 0; i < weights_.rows(); ++i) {
    const double d2 = (t[static_cast<size_t>(i)].p_vis_Rover - p_target_Rover).squaredNorm();
    cv += std::exp(-0.5 * d2 / (length_scale_ * length_scale_)) * weights_.row(i).transpose();
  }
  return cv;
}

}  // namespace vgm
