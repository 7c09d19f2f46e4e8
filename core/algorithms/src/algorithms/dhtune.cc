// DHTune: a Ceres fit of the arm's DH parameters, base and tool point to the training samples,
// measured where the data are measured: in pixels, through the nominal cameras.
#include "vgm/algorithms/dhtune.h"

#include <ceres/ceres.h>
#include <ceres/dynamic_autodiff_cost_function.h>
#include <ceres/normal_prior.h>

#include <filesystem>
#include <memory>

#include "algorithms/ceres_fit.h"
#include "algorithms/sensitivity.h"
#include "camera/jet_scalar.h"
#include "vgm/arm/dh_template.h"
#include "vgm/camera/projection.h"
#include "vgm/io/text.h"

namespace vgm {
namespace {

struct DhTuneReprojection {
  DhTuneReprojection(const NominalSystem& nominal, const Sample& sample, double sigma_px)
      : num_joints_(nominal.arm.NumJoints()),
        q_(sample.q.data(), sample.q.data() + sample.q.size()),
        left_kind_(nominal.left.kind),
        right_kind_(nominal.right.kind),
        uv_left_(sample.uv_left),
        uv_right_(sample.uv_right),
        sigma_px_(sigma_px) {
    nominal.left.ToParams(left_);
    nominal.right.ToParams(right_);
  }

  template <typename T>
  bool operator()(T const* const* params, T* residual) const {
    T p[3];
    DhToolPosition(num_joints_, params[0], q_.data(), p);
    const double* cameras[2] = {left_, right_};
    const CameraModelKind kinds[2] = {left_kind_, right_kind_};
    const Eigen::Vector2d* pixels[2] = {&uv_left_, &uv_right_};
    for (int k = 0; k < 2; ++k) {
      T m[kMaxCameraParams];
      for (int i = 0; i < kMaxCameraParams; ++i) m[i] = T(cameras[k][i]);
      T uv[2];
      if (ProjectToPixel(kinds[k], m, p, uv) != CameraResult::kOk) return false;
      residual[2 * k] = (uv[0] - pixels[k]->x()) / sigma_px_;
      residual[2 * k + 1] = (uv[1] - pixels[k]->y()) / sigma_px_;
    }
    return true;
  }

  static ceres::CostFunction* Create(const NominalSystem& nominal, const Sample& sample,
                                     double sigma_px) {
    auto* cost = new ceres::DynamicAutoDiffCostFunction<DhTuneReprojection, 8>(
        new DhTuneReprojection(nominal, sample, sigma_px));
    cost->AddParameterBlock(NumArmParams(nominal.arm.NumJoints()));
    cost->SetNumResiduals(4);
    return cost;
  }

  int num_joints_;
  std::vector<double> q_;
  CameraModelKind left_kind_, right_kind_;
  double left_[kMaxCameraParams];
  double right_[kMaxCameraParams];
  Eigen::Vector2d uv_left_, uv_right_;
  double sigma_px_;
};

}  // namespace

Status DhTuneAlgorithm::FitModel(const NominalSystem& nominal, const std::vector<Sample>& train,
                                 const FitOptions& options) {
  models_ = nominal;
  SetTrainingPoses(nominal, train, options);
  const int n = nominal.arm.NumJoints();
  const std::vector<double> nominal_params = ArmToParams(nominal.arm);
  const Eigen::VectorXd prior =
      Eigen::Map<const Eigen::VectorXd>(nominal_params.data(), nominal_params.size());
  std::vector<double> params = ArmToParams(options.initial ? options.initial->arm : nominal.arm);

  const Eigen::MatrixXd information = internal::ArmPriorSigma(n).cwiseInverse().asDiagonal();
  std::unique_ptr<ceres::Problem> problem;
  auto solve = [&](double scale_px, bool robust) {
    problem = std::make_unique<ceres::Problem>();
    for (size_t i = 0; i < train.size(); ++i) {
      problem->AddResidualBlock(DhTuneReprojection::Create(nominal, train[i], scale_px),
                                internal::SampleLoss(options, i, robust), params.data());
    }
    problem->AddResidualBlock(new ceres::NormalPrior(information, prior), nullptr, params.data());
    ceres::Solver::Summary summary;
    ceres::Solve(internal::SolverOptions(options), problem.get(), &summary);
    return summary;
  };
  auto residuals = [&] {
    const DhChain chain(ArmFromParams(nominal.arm, params.data()));
    std::vector<double> out;
    for (const Sample& s : train) {
      const Eigen::Vector3d p = chain.ToolPosition(s.q);
      for (const auto& [camera, uv] :
           {std::pair{&nominal.left, s.uv_left}, std::pair{&nominal.right, s.uv_right}}) {
        const auto projected = ProjectToPixel(*camera, p);
        if (!projected.ok()) continue;
        out.push_back(projected->x() - uv.x());
        out.push_back(projected->y() - uv.y());
      }
    }
    return out;
  };
  VGM_ASSIGN_OR_RETURN(const internal::RobustSolve solved,
                       internal::SolveWithRobustScale(options, "DHTune", solve, residuals));
  models_.arm = ArmFromParams(nominal.arm, params.data());
  covariance_ =
      internal::ParameterCovariance(problem.get(), {params.data()}, solved.summary, options);
  detection_sigma_px_ = solved.sigma_px * std::sqrt(internal::ReducedChiSquare(solved.summary));

  const DhChain before(nominal.arm), after(models_.arm);
  std::vector<Eigen::Vector3d> p_before, p_after;
  for (const Sample& s : train) {
    p_before.push_back(before.ToolPosition(s.q));
    p_after.push_back(after.ToolPosition(s.q));
  }
  report_ = FitReport{};
  report_.algorithm = Name();
  report_.sample_count = static_cast<int>(train.size());
  report_.residual_unit = "px";
  report_.residual_before = RmsReprojection(nominal, p_before, train);
  report_.residual_after = RmsReprojection(nominal, p_after, train);
  report_.sample_residuals = SampleReprojections(nominal, p_after, train);
  std::vector<double> per_sample;
  for (size_t i = 0; i < train.size(); ++i) {
    per_sample.push_back(StereoResidualNorm(nominal, p_after[i], train[i]));
  }
  ReportDownweighted(per_sample, options.robust_sigmas, solved.sigma_px, "", &report_);
  report_.robust_scale_source = solved.source;
  return Status::Ok();
}

Eigen::Matrix3d DhTuneAlgorithm::ModelCovariance(const Proposal& proposal) const {
  const std::vector<double> params = ArmToParams(models_.arm);
  const int n = models_.arm.NumJoints();
  if (covariance_.rows() != static_cast<int>(params.size())) return Eigen::Matrix3d::Zero();
  // Where the commanded joints put the fiducial, as the arm's parameters vary.
  const auto jacobian = internal::CentralDifferences(params, [&](const std::vector<double>& x) {
    Eigen::Vector3d p;
    DhToolPosition(n, x.data(), proposal.q.data(), p.data());
    return std::optional<Eigen::Vector3d>(p);
  });
  return *jacobian * covariance_ * jacobian->transpose();
}

ModelFiles DhTuneAlgorithm::StandardFiles() const {
  return {{"arm.json", FormatArmModel(models_.arm)}};
}

}  // namespace vgm
