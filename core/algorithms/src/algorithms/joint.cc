#include "vgm/algorithms/joint.h"

#include <ceres/ceres.h>
#include <ceres/dynamic_autodiff_cost_function.h>
#include <ceres/normal_prior.h>

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "algorithms/ceres_fit.h"
#include "algorithms/sensitivity.h"
#include "camera/jet_scalar.h"
#include "vgm/arm/dh_template.h"
#include "vgm/camera/model_io.h"
#include "vgm/camera/projection.h"
#include "vgm/io/text.h"
#include "vgm/stereo/triangulate.h"

namespace vgm {
namespace {

constexpr int kCameraBlock = 21;                   // C A H V O R E
const double kGravity_Rover[3] = {0.0, 0.0, 1.0};  // z is down in the rover frame
constexpr double kCompliancePriorSigma = 0.01;     // rad/m: ~7 mrad at full reach, far above droop

struct JointReprojection {
  JointReprojection(const NominalSystem& nominal, const Sample& sample, double sigma_px)
      : num_joints_(nominal.arm.NumJoints()),
        q_(sample.q.data(), sample.q.data() + sample.q.size()),
        kinds_{nominal.left.kind, nominal.right.kind},
        linearity_{nominal.left.linearity, nominal.right.linearity},
        uv_{sample.uv_left, sample.uv_right},
        sigma_px_(sigma_px) {}

  template <typename T>
  bool operator()(T const* const* params, T* residual) const {
    T p[3];
    DhToolPositionCompliant(num_joints_, params[2], params[3], q_.data(), kGravity_Rover, p);
    for (int k = 0; k < 2; ++k) {
      T m[kMaxCameraParams];
      for (int i = 0; i < kCameraBlock; ++i) m[i] = params[k][i];
      m[kParamLinearity] = T(linearity_[k]);
      T uv[2];
      if (ProjectToPixel(kinds_[k], m, p, uv) != CameraResult::kOk) return false;
      residual[2 * k] = (uv[0] - uv_[k].x()) / sigma_px_;
      residual[2 * k + 1] = (uv[1] - uv_[k].y()) / sigma_px_;
    }
    return true;
  }

  static ceres::CostFunction* Create(const NominalSystem& nominal, const Sample& sample,
                                     double sigma_px) {
    auto* cost = new ceres::DynamicAutoDiffCostFunction<JointReprojection, 10>(
        new JointReprojection(nominal, sample, sigma_px));
    cost->AddParameterBlock(kCameraBlock);
    cost->AddParameterBlock(kCameraBlock);
    cost->AddParameterBlock(NumArmParams(nominal.arm.NumJoints()));
    cost->AddParameterBlock(nominal.arm.NumJoints());
    cost->SetNumResiduals(4);
    return cost;
  }

  int num_joints_;
  std::vector<double> q_;
  CameraModelKind kinds_[2];
  double linearity_[2];
  Eigen::Vector2d uv_[2];
  double sigma_px_;
};

ceres::Manifold* CameraManifold() {
  // C | A (unit) | H V | O (unit) | R E
  return new ceres::ProductManifold<ceres::EuclideanManifold<3>, ceres::SphereManifold<3>,
                                    ceres::EuclideanManifold<6>, ceres::SphereManifold<3>,
                                    ceres::EuclideanManifold<6>>();
}

Eigen::VectorXd CameraPriorSigmaVector() {
  Eigen::VectorXd sigma(kCameraBlock);
  for (int b = 0; b < 7; ++b) sigma.segment<3>(3 * b).setConstant(internal::kCameraPriorSigma[b]);
  return sigma;
}

}  // namespace

Status JointAlgorithm::FitModel(const NominalSystem& nominal, const std::vector<Sample>& train,
                                const FitOptions& options) {
  models_ = nominal;
  SetTrainingPoses(nominal, train, options);
  const int n = nominal.arm.NumJoints();
  double camera_prior[2][kMaxCameraParams];
  nominal.left.ToParams(camera_prior[0]);
  nominal.right.ToParams(camera_prior[1]);
  const std::vector<double> nominal_arm = ArmToParams(nominal.arm);
  const Eigen::VectorXd arm_prior =
      Eigen::Map<const Eigen::VectorXd>(nominal_arm.data(), nominal_arm.size());
  const NominalSystem& start = options.initial ? *options.initial : nominal;
  double left[kMaxCameraParams], right[kMaxCameraParams];
  start.left.ToParams(left);
  start.right.ToParams(right);
  std::vector<double> arm = ArmToParams(start.arm);
  compliance_.assign(static_cast<size_t>(n), 0.0);
  const Eigen::VectorXd camera_information = CameraPriorSigmaVector().cwiseInverse();
  std::unique_ptr<ceres::Problem> problem;
  auto solve = [&](double scale_px, bool robust) {
    problem = std::make_unique<ceres::Problem>();
    for (size_t i = 0; i < train.size(); ++i) {
      problem->AddResidualBlock(JointReprojection::Create(nominal, train[i], scale_px),
                                internal::SampleLoss(options, i, robust), left, right, arm.data(),
                                compliance_.data());
    }
    for (int k = 0; k < 2; ++k) {
      double* camera = k == 0 ? left : right;
      problem->AddResidualBlock(
          new ceres::NormalPrior(Eigen::MatrixXd(camera_information.asDiagonal()),
                                 Eigen::Map<const Eigen::VectorXd>(camera_prior[k], kCameraBlock)),
          nullptr, camera);
      problem->SetManifold(camera, CameraManifold());
    }
    problem->AddResidualBlock(
        new ceres::NormalPrior(
            Eigen::MatrixXd(internal::ArmPriorSigma(n).cwiseInverse().asDiagonal()), arm_prior),
        nullptr, arm.data());
    // The gauge: the arm base stays where the nominal model puts it.
    problem->SetManifold(
        arm.data(), new ceres::SubsetManifold(static_cast<int>(arm.size()), {0, 1, 2, 3, 4, 5}));
    problem->AddResidualBlock(
        new ceres::NormalPrior(Eigen::MatrixXd::Identity(n, n) / kCompliancePriorSigma,
                               Eigen::VectorXd::Zero(n)),
        nullptr, compliance_.data());
    ceres::Solver::Summary summary;
    ceres::Solve(internal::SolverOptions(options), problem.get(), &summary);
    return summary;
  };
  auto residuals = [&] {
    std::vector<double> out;
    for (const Sample& s : train) {
      JointReprojection cost(nominal, s, 1.0);
      const double* blocks[4] = {left, right, arm.data(), compliance_.data()};
      double r[4];
      if (!cost(blocks, r)) continue;
      out.insert(out.end(), r, r + 4);
    }
    return out;
  };
  VGM_ASSIGN_OR_RETURN(const internal::RobustSolve solved,
                       internal::SolveWithRobustScale(options, "joint", solve, residuals));
  covariance_ = internal::ParameterCovariance(
      problem.get(), {left, right, arm.data(), compliance_.data()}, solved.summary, options);
  models_.left.SetParams(left);
  models_.right.SetParams(right);
  models_.arm = ArmFromParams(nominal.arm, arm.data());
  detection_sigma_px_ = solved.sigma_px * std::sqrt(internal::ReducedChiSquare(solved.summary));

  std::vector<Eigen::Vector3d> p_before, p_after;
  const DhChain before(nominal.arm);
  for (const Sample& s : train) {
    p_before.push_back(before.ToolPosition(s.q));
    p_after.push_back(ModelToolPosition(s.q));
  }
  report_ = FitReport{};
  report_.algorithm = Name();
  report_.sample_count = static_cast<int>(train.size());
  report_.residual_unit = "px";
  report_.residual_before = RmsReprojection(nominal, p_before, train);
  report_.residual_after = RmsReprojection(models_, p_after, train);
  report_.sample_residuals = SampleReprojections(models_, p_after, train);
  std::vector<double> per_sample;
  for (size_t i = 0; i < train.size(); ++i) {
    per_sample.push_back(StereoResidualNorm(models_, p_after[i], train[i]));
  }
  ReportDownweighted(per_sample, options.robust_sigmas, solved.sigma_px, "", &report_);
  report_.robust_scale_source = solved.source;
  return Status::Ok();
}

Eigen::Vector3d JointAlgorithm::ModelToolPosition(const Eigen::VectorXd& q) const {
  const std::vector<double> arm = ArmToParams(models_.arm);
  Eigen::Vector3d p;
  DhToolPositionCompliant(models_.arm.NumJoints(), arm.data(), compliance_.data(), q.data(),
                          kGravity_Rover, p.data());
  return p;
}

StatusOr<Eigen::VectorXd> JointAlgorithm::SolveArm(const Eigen::Vector3d& p_Rover,
                                                   const Eigen::VectorXd& reference) const {
  return DhChain(models_.arm)
      .SolveActualPosition(p_Rover, reference,
                           [this](const Eigen::VectorXd& q) { return ModelToolPosition(q); });
}

Eigen::Matrix3d JointAlgorithm::ModelCovariance(const Proposal& proposal) const {
  // The miss is FK(q; arm, compliance) - triangulate(uv; cameras): both vary with the parameters.
  const int n = models_.arm.NumJoints();
  const std::vector<double> arm = ArmToParams(models_.arm);
  const int total = 2 * kCameraBlock + static_cast<int>(arm.size()) + n;
  if (covariance_.rows() != total) return Eigen::Matrix3d::Zero();
  const auto jl = internal::TriangulationJacobian(models_.left, models_.right, true, kCameraBlock,
                                                  proposal.uv_left, proposal.uv_right);
  const auto jr = internal::TriangulationJacobian(models_.left, models_.right, false, kCameraBlock,
                                                  proposal.uv_left, proposal.uv_right);
  std::vector<double> all = arm;
  all.insert(all.end(), compliance_.begin(), compliance_.end());
  const auto ja = internal::CentralDifferences(all, [&](const std::vector<double>& x) {
    Eigen::Vector3d p;
    DhToolPositionCompliant(n, x.data(), x.data() + arm.size(), proposal.q.data(), kGravity_Rover,
                            p.data());
    return std::optional<Eigen::Vector3d>(p);
  });
  if (!jl || !jr || !ja) return Eigen::Matrix3d::Zero();
  Eigen::MatrixXd jacobian(3, total);
  jacobian << -*jl, -*jr, *ja;
  return jacobian * covariance_ * jacobian.transpose();
}

ModelFiles JointAlgorithm::StandardFiles() const {
  nlohmann::json j;
  j["compliance_rad_per_m"] = compliance_;
  j["gravity_Rover"] = {kGravity_Rover[0], kGravity_Rover[1], kGravity_Rover[2]};
  return {{"left.cahvore", FormatCameraModel(models_.left)},
          {"right.cahvore", FormatCameraModel(models_.right)},
          {"arm.json", FormatArmModel(models_.arm)},
          {"compliance.json", j.dump(2) + "\n"}};
}

}  // namespace vgm
