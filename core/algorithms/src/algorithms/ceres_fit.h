// What the Ceres-based fits share: the robust, weighted loss and the solver settings.
#pragma once

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "vgm/algorithms/algorithm.h"
#include "vgm/arm/dh_template.h"

namespace vgm::internal {

// A Cauchy loss beyond robust_sigmas (residuals are whitened by the fit's residual scale), or
// none (robust = false: plain least squares), scaled by the sample's weight.
inline ceres::LossFunction* SampleLoss(const FitOptions& options, size_t sample, bool robust) {
  const double weight = sample < options.weights.size() ? options.weights[sample] : 1.0;
  return new ceres::ScaledLoss(robust ? new ceres::CauchyLoss(options.robust_sigmas) : nullptr,
                               weight, ceres::TAKE_OWNERSHIP);
}

// A nominal camera's stated 1-sigma uncertainty per parameter block (C A H V O R E):
// C 5 mm; A and O 0.01 (~0.6 deg); H and V 5 px (focal 0.3 %, principal point 3 px); R 0.01;
// E 1 mm. What the priors weigh: with few samples a fit stays near the nominal model.
inline constexpr double kCameraPriorSigma[7] = {0.005, 0.01, 5.0, 5.0, 0.01, 0.01, 0.001};

// A nominal arm's stated 1-sigma uncertainty in the layout of dh_template.h: base 5 mm and
// 0.01 rad, links 5 mm and 0.01 rad, joint offsets 0.02 rad, tool point 2 mm.
inline Eigen::VectorXd ArmPriorSigma(int num_joints) {
  Eigen::VectorXd sigma(NumArmParams(num_joints));
  sigma.head<3>().setConstant(0.005);
  sigma.segment<3>(3).setConstant(0.01);
  for (int i = 0; i < num_joints; ++i) {
    sigma.segment<4>(kArmBaseParams + kArmParamsPerJoint * i) << 0.005, 0.01, 0.005, 0.02;
  }
  sigma.tail<3>().setConstant(0.002);
  return sigma;
}

inline ceres::Solver::Options SolverOptions(const FitOptions& options) {
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = options.max_iterations;
  solver.function_tolerance = 1e-12;
  solver.gradient_tolerance = 1e-14;
  solver.parameter_tolerance = 1e-12;
  solver.logging_type = ceres::SILENT;
  solver.num_threads = 1;
  return solver;
}

}  // namespace vgm::internal

namespace vgm::internal {

// The reduced chi-square of a fit whose residuals are whitened by the stated sigma: the a
// posteriori variance factor. 1 (the stated sigma) when too few degrees of freedom remain to
// estimate it.
inline double ReducedChiSquare(const ceres::Solver::Summary& summary) {
  const int dof = summary.num_residuals - summary.num_effective_parameters;
  return dof >= 5 ? 2.0 * summary.final_cost / dof : 1.0;
}

// The covariance of `blocks` (concatenated, ambient coordinates) at the solution, scaled by the
// a posteriori variance factor: the residuals, not the stated sigma, set the noise level (model
// inadequacy widens it, a detector better than stated narrows it). Empty when Ceres cannot
// compute it or the fit asked for none.
inline Eigen::MatrixXd ParameterCovariance(ceres::Problem* problem,
                                           const std::vector<const double*>& blocks,
                                           const ceres::Solver::Summary& summary,
                                           const FitOptions& fit) {
  if (!fit.covariance) return {};
  ceres::Covariance::Options options;
  options.algorithm_type = ceres::DENSE_SVD;
  options.null_space_rank = -1;  // pseudo-inverse: the priors usually make it full rank anyway
  options.num_threads = 1;
  ceres::Covariance covariance(options);
  std::vector<std::pair<const double*, const double*>> pairs;
  int size = 0;
  for (size_t i = 0; i < blocks.size(); ++i) {
    size += problem->ParameterBlockSize(blocks[i]);
    for (size_t j = i; j < blocks.size(); ++j) pairs.emplace_back(blocks[i], blocks[j]);
  }
  if (!covariance.Compute(pairs, problem)) return {};
  Eigen::MatrixXd out(size, size);
  if (!covariance.GetCovarianceMatrix(blocks, out.data())) return {};
  return out * ReducedChiSquare(summary);
}

}  // namespace vgm::internal

namespace vgm::internal {

// A solve that did not reach a usable minimum is refused, not reported as a fit: a model from a
// solver that gave up would be proposed as if it were one.
inline Status CheckConverged(const ceres::Solver::Summary& summary, const std::string& what,
                             const FitOptions& options) {
  if (!summary.IsSolutionUsable() || !std::isfinite(summary.final_cost)) {
    return NoSolution(what + ": the solver found no usable solution (" + summary.message + ")");
  }
  // Out of iterations but no longer moving (the last step changed the cost by less than a
  // millionth): a minimum for every purpose here, reached slowly (a flat valley of the gauge).
  auto stalled = [&] {
    if (summary.iterations.size() < 2) return false;
    const ceres::IterationSummary& last = summary.iterations.back();
    return std::abs(last.cost_change) <= 1e-6 * std::max(last.cost, 1e-300);
  };
  if (summary.termination_type == ceres::NO_CONVERGENCE && options.require_convergence &&
      !stalled()) {
    return NoSolution(what + ": the solver did not converge in " +
                      std::to_string(summary.iterations.size() - 1) + " iterations (" +
                      summary.message + ")");
  }
  return Status::Ok();
}

// 1.4826 x the median absolute residual component: the standard deviation of Gaussian
// residuals, unmoved by a few gross ones.
inline double MadSigma(std::vector<double> components) {
  if (components.empty()) return 0;
  for (double& c : components) c = std::abs(c);
  const auto middle = components.begin() + static_cast<long>(components.size() / 2);
  std::nth_element(components.begin(), middle, components.end());
  return 1.4826 * *middle;
}

// What SolveWithRobustScale settled on.
struct RobustSolve {
  double sigma_px = 0;  // the residual scale that whitened the data and set the robust loss
  std::string source;   // why that scale
  ceres::Solver::Summary summary;  // of the last solve
};

// A fit's residuals hold the detector's noise and whatever the model cannot represent (for
// DHTune, the cameras' errors; for HIPS, the arm's). Whitened by the detector's stated sigma,
// every sample would look like an outlier to the robust loss, and the data would outweigh the
// priors as if the model held everything they show; so the residual scale is the residuals' own
// robust spread (MadSigma, never below the stated sigma). It is measured where the model fits
// the data as well as it can -- a plain least-squares solve first (a few gross rows do not move
// the median) -- then robust solves at that scale, re-measured until it settles. With as few
// residuals as parameters the fit leaves almost none and the stated sigma is the scale: the
// rule needs no threshold on the degrees of freedom.
//   solve(scale_px, robust): builds the problem whitened by scale_px, with the robust loss or
//                            plain least squares, and solves it, warm-starting from the current
//                            parameters;
//   residuals():             every residual component at the current parameters (px).
template <typename SolveFn, typename ResidualFn>
StatusOr<RobustSolve> SolveWithRobustScale(const FitOptions& options, const std::string& what,
                                           SolveFn&& solve, ResidualFn&& residuals) {
  RobustSolve out;
  if (options.robust_scale_px > 0) {
    out.sigma_px = options.robust_scale_px;
    out.source = "given";
    out.summary = solve(out.sigma_px, true);
    VGM_RETURN_IF_ERROR(CheckConverged(out.summary, what, options));
    return out;
  }
  auto estimate = [&] { return std::max(options.sigma_px, MadSigma(residuals())); };
  // Only a start for the robust solves: a usable solution is enough.
  FitOptions start = options;
  start.require_convergence = false;
  VGM_RETURN_IF_ERROR(CheckConverged(solve(options.sigma_px, false), what, start));
  double sigma = estimate();
  constexpr int kMaxSolves = 4;
  for (int i = 0; i < kMaxSolves; ++i) {
    out.summary = solve(sigma, true);
    VGM_RETURN_IF_ERROR(CheckConverged(out.summary, what, options));
    const double next = estimate();
    const bool settled = std::abs(next - sigma) <= 0.15 * sigma;
    out.sigma_px = sigma;
    if (settled) break;
    sigma = next;
  }
  out.source = out.sigma_px > options.sigma_px
                   ? "the residuals' robust spread (1.4826 x median |r|), above the stated " +
                         FormatPx(options.sigma_px)
                   : "the detector's stated sigma (the residuals' robust spread is below it)";
  return out;
}

}  // namespace vgm::internal
