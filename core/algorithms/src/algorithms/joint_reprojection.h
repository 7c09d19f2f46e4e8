// joint's cost for one training row, private to the algorithms library (and its tests, which hold
// its Jacobian to central differences).
#pragma once

#include <ceres/cost_function.h>

#include "vgm/algorithms/algorithm.h"

namespace vgm::internal {

inline constexpr int kJointCameraBlock = 21;  // C A H V O R E; the linearity is the nominal's

// The row's four pixel residuals (left u v, right u v), whitened by sigma_px, over the parameter
// blocks left camera (21), right camera (21), arm (NumArmParams), compliance (one per joint,
// rad/m) and backlash (one per joint, rad). With analytic Jacobians.
ceres::CostFunction* CreateJointReprojection(const NominalSystem& nominal, const Sample& sample,
                                             double sigma_px);

}  // namespace vgm::internal
