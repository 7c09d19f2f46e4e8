// HIPS: a Ceres fit of all CAHVORE parameters of each camera to the training samples.
#include "vgm/algorithms/hips.h"

#include <ceres/ceres.h>
#include <ceres/normal_prior.h>

#include <filesystem>
#include <limits>
#include <memory>

#include "algorithms/camera_cost.h"
#include "algorithms/ceres_fit.h"
#include "algorithms/sensitivity.h"
#include "camera/jet_scalar.h"
#include "vgm/camera/model_io.h"
#include "vgm/camera/projection.h"
#include "vgm/io/text.h"
#include "vgm/stereo/triangulate.h"

namespace vgm {
namespace {

using internal::HipsReprojection;
using internal::kBlocks;

// What fitting one camera gave.
struct CameraFit {
  Eigen::MatrixXd covariance;  // of the camera's NumParams()
  double chi2 = 1;             // reduced chi-square at the residual scale
  double sigma_px = 0;         // the residual scale
  std::string scale_source;
  std::vector<double> residual_px;  // per sample
};

// Fits one camera to the fiducial's pixels at the given points.
// `camera` holds the nominal model (the prior) on entry, the fit on return; the solve starts at
// `start`.
StatusOr<CameraFit> FitCamera(const std::vector<Eigen::Vector3d>& points,
                              const std::vector<Eigen::Vector2d>& pixels, const FitOptions& options,
                              const std::string& what, const CameraModel& start,
                              CameraModel* camera) {
  double nominal[kMaxCameraParams];
  camera->ToParams(nominal);
  double params[kMaxCameraParams];
  start.ToParams(params);
  double* blocks[kBlocks];
  for (int b = 0; b < kBlocks; ++b) blocks[b] = params + 3 * b;
  const int used_blocks = internal::UsedCameraBlocks(camera->kind);
  std::unique_ptr<ceres::Problem> problem;
  auto solve = [&](double scale_px, bool robust) {
    problem = std::make_unique<ceres::Problem>();
    for (size_t i = 0; i < points.size(); ++i) {
      problem->AddResidualBlock(
          HipsReprojection::Create(camera->kind, camera->linearity, points[i], pixels[i], scale_px),
          internal::SampleLoss(options, i, robust), blocks[0], blocks[1], blocks[2], blocks[3],
          blocks[4], blocks[5], blocks[6]);
    }
    for (int b = 0; b < kBlocks; ++b) {
      if (b >= used_blocks) {
        if (!points.empty()) problem->SetParameterBlockConstant(blocks[b]);
        continue;
      }
      const Eigen::Matrix3d information =
          Eigen::Matrix3d::Identity() / internal::kCameraPriorSigma[b];
      problem->AddResidualBlock(
          new ceres::NormalPrior(information, Eigen::Map<const Eigen::Vector3d>(nominal + 3 * b)),
          nullptr, blocks[b]);
      if (b == 1 || b == 4) problem->SetManifold(blocks[b], new ceres::SphereManifold<3>());
    }
    ceres::Solver::Summary summary;
    ceres::Solve(internal::SolverOptions(options), problem.get(), &summary);
    return summary;
  };
  auto residuals = [&] {
    CameraModel current = *camera;
    current.SetParams(params);
    std::vector<double> out;
    for (size_t i = 0; i < points.size(); ++i) {
      const auto uv = ProjectToPixel(current, points[i]);
      if (!uv.ok()) continue;
      out.push_back(uv->x() - pixels[i].x());
      out.push_back(uv->y() - pixels[i].y());
    }
    return out;
  };
  VGM_ASSIGN_OR_RETURN(const internal::RobustSolve solved,
                       internal::SolveWithRobustScale(options, what, solve, residuals));
  camera->SetParams(params);
  CameraFit out;
  out.chi2 = internal::ReducedChiSquare(solved.summary);
  out.sigma_px = solved.sigma_px;
  out.scale_source = solved.source;
  // The covariance of the used blocks; a general CAHVORE's linearity is not fit (zero).
  const std::vector<const double*> used(blocks, blocks + used_blocks);
  Eigen::MatrixXd fitted =
      internal::ParameterCovariance(problem.get(), used, solved.summary, options);
  out.covariance.setZero(camera->NumParams(), camera->NumParams());
  if (fitted.rows() == 3 * used_blocks)
    out.covariance.topLeftCorner(3 * used_blocks, 3 * used_blocks) = fitted;
  for (size_t i = 0; i < points.size(); ++i) {
    const auto uv = ProjectToPixel(*camera, points[i]);
    out.residual_px.push_back(uv.ok() ? (*uv - pixels[i]).norm()
                                      : std::numeric_limits<double>::infinity());
  }
  return out;
}

// The workspace covariance the two cameras' parameter covariances give the point triangulated
// from uv (first order).
Eigen::Matrix3d TriangulationModelCovariance(const CameraModel& left, const CameraModel& right,
                                             const Eigen::MatrixXd& covariance_left,
                                             const Eigen::MatrixXd& covariance_right,
                                             const Eigen::Vector2d& uv_left,
                                             const Eigen::Vector2d& uv_right) {
  const int nl = left.NumParams(), nr = right.NumParams();
  if (covariance_left.rows() != nl || covariance_right.rows() != nr) return Eigen::Matrix3d::Zero();
  const auto jl = internal::TriangulationJacobian(left, right, true, nl, uv_left, uv_right);
  const auto jr = internal::TriangulationJacobian(left, right, false, nr, uv_left, uv_right);
  if (!jl || !jr) return Eigen::Matrix3d::Zero();
  return *jl * covariance_left * jl->transpose() + *jr * covariance_right * jr->transpose();
}

}  // namespace

Status HipsAlgorithm::FitModel(const NominalSystem& nominal, const std::vector<Sample>& train,
                               const FitOptions& options) {
  models_ = nominal;
  SetTrainingPoses(nominal, train, options);
  const internal::CameraSamples data = internal::NominalFiducialPixels(nominal, train);
  const std::vector<Eigen::Vector3d>& points = data.points;
  report_ = FitReport{};
  report_.algorithm = Name();
  report_.sample_count = static_cast<int>(train.size());
  report_.residual_unit = "px";
  report_.residual_before = RmsReprojection(nominal, points, train);
  const NominalSystem& start = options.initial ? *options.initial : nominal;
  VGM_ASSIGN_OR_RETURN(
      const CameraFit left,
      FitCamera(points, data.left_px, options, "HIPS left camera", start.left, &models_.left));
  VGM_ASSIGN_OR_RETURN(
      const CameraFit right,
      FitCamera(points, data.right_px, options, "HIPS right camera", start.right, &models_.right));
  covariance_left_ = left.covariance;
  covariance_right_ = right.covariance;
  detection_sigma_px_ = std::sqrt(0.5 * (left.chi2 * left.sigma_px * left.sigma_px +
                                         right.chi2 * right.sigma_px * right.sigma_px));
  // A row is discounted when either camera's residual was.
  ReportDownweighted(left.residual_px, options.robust_sigmas, left.sigma_px, "left camera ",
                     &report_);
  ReportDownweighted(right.residual_px, options.robust_sigmas, right.sigma_px, "right camera ",
                     &report_);
  report_.robust_scale_px = std::max(left.sigma_px, right.sigma_px);
  report_.robust_scale_source = "left " + FormatPx(left.sigma_px) + ", right " +
                                FormatPx(right.sigma_px) + ": " + left.scale_source;
  report_.residual_after = RmsReprojection(models_, points, train);
  report_.sample_residuals = SampleReprojections(models_, points, train);
  return Status::Ok();
}

Eigen::Matrix3d HipsAlgorithm::ModelCovariance(const Proposal& proposal) const {
  return TriangulationModelCovariance(models_.left, models_.right, covariance_left_,
                                      covariance_right_, proposal.uv_left, proposal.uv_right);
}

ModelFiles HipsAlgorithm::StandardFiles() const {
  return {{"left.cahvore", FormatCameraModel(models_.left)},
          {"right.cahvore", FormatCameraModel(models_.right)}};
}

}  // namespace vgm
