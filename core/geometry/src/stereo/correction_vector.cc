#include "vgm/stereo/correction_vector.h"

#include "vgm/stereo/triangulate.h"

namespace vgm {

StatusOr<CorrectionVector> MeasureCorrectionVector(const NominalSystem& nominal,
                                                   const Eigen::Vector3d& p_kin_Rover,
                                                   const Eigen::Vector2d& uv_left,
                                                   const Eigen::Vector2d& uv_right,
                                                   double sigma_px) {
  VGM_ASSIGN_OR_RETURN(const StereoPoint vis,
                       Triangulate(nominal.left, nominal.right, uv_left, uv_right, sigma_px));
  return CorrectionVector{vis.p_Rover, p_kin_Rover - vis.p_Rover, vis.covariance};
}

}  // namespace vgm
