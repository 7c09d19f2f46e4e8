// What the Ceres-based fits share: the robust, weighted loss and the solver settings.
#pragma once

#include <ceres/ceres.h>

#include "vgm/algorithms/algorithm.h"
#include "vgm/arm/dh_template.h"

namespace vgm::internal {

// Cauchy loss beyond `robust_sigmas` (residuals are whitened by sigma_px), scaled by the
// sample's weight.
inline ceres::LossFunction* SampleLoss(const FitOptions& options, size_t sample) {
  const double weight = sample < options.weights.size() ? options.weights[sample] : 1.0;
  return new ceres::ScaledLoss(new ceres::CauchyLoss(options.robust_sigmas), weight,
                               ceres::TAKE_OWNERSHIP);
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

inline ceres::Solver::Options SolverOptions() {
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = 100;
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
// compute it.
inline Eigen::MatrixXd ParameterCovariance(ceres::Problem* problem,
                                           const std::vector<const double*>& blocks,
                                           const ceres::Solver::Summary& summary) {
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
