// What the Ceres-based fits share: the robust, weighted loss and the solver settings.
#pragma once

#include <ceres/ceres.h>

#include "vgm/algorithms/algorithm.h"

namespace vgm::internal {

// Cauchy loss beyond `robust_sigmas` (residuals are whitened by sigma_px), scaled by the
// sample's weight.
inline ceres::LossFunction* SampleLoss(const FitOptions& options, size_t sample) {
  const double weight = sample < options.weights.size() ? options.weights[sample] : 1.0;
  return new ceres::ScaledLoss(new ceres::CauchyLoss(options.robust_sigmas), weight,
                               ceres::TAKE_OWNERSHIP);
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
