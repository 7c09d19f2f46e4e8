#include "vgm/algorithms/joint.h"

#include <ceres/ceres.h>
#include <ceres/normal_prior.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "algorithms/ceres_fit.h"
#include "algorithms/joint_reprojection.h"
#include "algorithms/sensitivity.h"
#include "camera/jet_scalar.h"
#include "vgm/arm/dh_template.h"
#include "vgm/camera/model_io.h"
#include "vgm/camera/projection.h"
#include "vgm/io/text.h"
#include "vgm/stereo/triangulate.h"

namespace vgm {
namespace {

constexpr int kCameraBlock = internal::kJointCameraBlock;
const double kGravity_Rover[3] = {0.0, 0.0, 1.0};  // z is down in the rover frame
constexpr double kCompliancePriorSigma = 0.01;     // rad/m: ~7 mrad at full reach, far above droop
// rad: half a degree of lost motion, far above what a planetary arm's gear trains leave.
constexpr double kBacklashPriorSigma = 0.5 * M_PI / 180;

// One training row's four pixel residuals. Its Jacobian is formed by the chain rule: the tool
// point and its derivatives with respect to the arm's blocks come from the chain's geometry
// (DhToolPositionCompliantJacobian), and each camera's projection with its derivatives with
// respect to the camera and the point from a Jet. Jets through the forward kinematics (one
// derivative per arm parameter, compliance and backlash: 51 for 7 joints) were most of the fit's
// time; before them, DynamicAutoDiffCostFunction differentiated the whole residual in strides of
// 10 and repeated the forward kinematics for every stride.
class JointReprojection final : public ceres::CostFunction {
 public:
  JointReprojection(const NominalSystem& nominal, const Sample& sample, double sigma_px)
      : num_joints_(nominal.arm.NumJoints()),
        q_(sample.q.data(), sample.q.data() + sample.q.size()),
        approach_(sample.q.size(), 0.0),
        kinds_{nominal.left.kind, nominal.right.kind},
        linearity_{nominal.left.linearity, nominal.right.linearity},
        uv_{sample.uv_left, sample.uv_right},
        sigma_px_(sigma_px) {
    VGM_CHECK(num_joints_ >= kMinJoints && num_joints_ <= kMaxJoints);
    VGM_CHECK(static_cast<int>(q_.size()) == num_joints_);
    if (sample.approach.size() == sample.q.size()) {
      approach_.assign(sample.approach.data(), sample.approach.data() + sample.approach.size());
    }
    set_num_residuals(4);
    for (int size :
         {kCameraBlock, kCameraBlock, NumArmParams(num_joints_), num_joints_, num_joints_}) {
      mutable_parameter_block_sizes()->push_back(size);
    }
  }

  // Blocks: left camera, right camera, arm, compliance, backlash.
  bool Evaluate(const double* const* params, double* residual, double** jacobians) const override {
    const int n = num_joints_;
    const int arm_size = NumArmParams(n);
    // The links lag the servos by the backlash on the side the joint was driven toward.
    double q[kMaxJoints] = {};
    for (int i = 0; i < n; ++i) q[i] = q_[static_cast<size_t>(i)] - params[4][i] * approach_[i];
    double p[3];
    if (jacobians == nullptr) {
      DhToolPositionCompliant(n, params[2], params[3], q, kGravity_Rover, p);
      for (int k = 0; k < 2; ++k) {
        double m[kMaxCameraParams];
        std::copy(params[k], params[k] + kCameraBlock, m);
        m[kParamLinearity] = linearity_[k];
        double uv[2];
        if (ProjectToPixel(kinds_[k], m, p, uv) != CameraResult::kOk) return false;
        for (int r = 0; r < 2; ++r) residual[2 * k + r] = (uv[r] - uv_[k][r]) / sigma_px_;
      }
      return true;
    }
    // The tool point's derivatives, column by column: arm, compliance, backlash (through q).
    double dp_darm[3 * (NumArmParams(kMaxJoints) + 2 * kMaxJoints)];
    double* dp_dcompliance = dp_darm + 3 * arm_size;
    double* dp_dbacklash = dp_dcompliance + 3 * n;
    DhToolPositionCompliantJacobian(n, params[2], params[3], q, kGravity_Rover, p, dp_darm,
                                    dp_dcompliance, dp_dbacklash);
    for (int i = 0; i < n; ++i) {
      for (int r = 0; r < 3; ++r) dp_dbacklash[3 * i + r] *= -approach_[i];
    }
    for (int k = 0; k < 2; ++k) {
      // The projection, differentiated with respect to the point (0..2) and the camera (3..).
      CameraJet m[kMaxCameraParams];
      for (int i = 0; i < kCameraBlock; ++i) m[i] = CameraJet(params[k][i], 3 + i);
      m[kParamLinearity] = CameraJet(linearity_[k]);
      const CameraJet p_jet[3] = {CameraJet(p[0], 0), CameraJet(p[1], 1), CameraJet(p[2], 2)};
      CameraJet uv[2];
      if (ProjectToPixel(kinds_[k], m, p_jet, uv) != CameraResult::kOk) return false;
      for (int r = 0; r < 2; ++r) {
        const int row = 2 * k + r;
        residual[row] = (uv[r].a - uv_[k][r]) / sigma_px_;
        for (int c = 0; c < 2; ++c) {
          if (jacobians[c] == nullptr) continue;
          double* dr_dcamera = jacobians[c] + row * kCameraBlock;
          for (int i = 0; i < kCameraBlock; ++i) {
            dr_dcamera[i] = c == k ? uv[r].v[3 + i] / sigma_px_ : 0.0;
          }
        }
        // The arm's blocks are laid out one after another in the point's derivatives.
        const int sizes[3] = {arm_size, n, n};
        for (int b = 0, offset = 0; b < 3; offset += sizes[b], ++b) {
          if (jacobians[2 + b] == nullptr) continue;
          for (int i = 0; i < sizes[b]; ++i) {
            const double* dp = dp_darm + 3 * (offset + i);
            jacobians[2 + b][row * sizes[b] + i] =
                (uv[r].v[0] * dp[0] + uv[r].v[1] * dp[1] + uv[r].v[2] * dp[2]) / sigma_px_;
          }
        }
      }
    }
    return true;
  }

 private:
  using CameraJet = ceres::Jet<double, 3 + kCameraBlock>;

  int num_joints_;
  std::vector<double> q_;
  std::vector<double> approach_;  // zero where the sample does not record its approach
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

// A camera's stated pose uncertainty (C, A, O) is mostly the pair's: a mount that shifted moves
// both cameras together, while the bar holds their relative pose far better. Relative to the arm,
// a rigid motion of the pair is the arm base's motion, so joint gives the pair's pose
// uncertainty to the base (added to the base's own) and leaves each camera this share of it,
// with its intrinsics' (H, V, R, E) whole. Without the split, each camera's pose was free at the
// full size on its own, and that freedom cost more in variance than the pair's errors hold.
constexpr double kCameraOwnPoseShare = 0.2;  // C 1 mm, A and O 2 mrad (0.1 deg) per camera

Eigen::VectorXd CameraPriorSigmaVector() {
  Eigen::VectorXd sigma(kCameraBlock);
  for (int b = 0; b < 7; ++b) sigma.segment<3>(3 * b).setConstant(internal::kCameraPriorSigma[b]);
  for (int b : {0, 1, 4}) sigma.segment<3>(3 * b) *= kCameraOwnPoseShare;
  return sigma;
}

Eigen::VectorXd ArmPriorSigmaVector(int num_joints) {
  Eigen::VectorXd sigma = internal::ArmPriorSigma(num_joints);
  for (int i = 0; i < 3; ++i) {
    sigma[i] = std::hypot(sigma[i], internal::kCameraPriorSigma[0]);
    sigma[3 + i] = std::hypot(sigma[3 + i], internal::kCameraPriorSigma[1]);
  }
  return sigma;
}

}  // namespace

namespace internal {

ceres::CostFunction* CreateJointReprojection(const NominalSystem& nominal, const Sample& sample,
                                             double sigma_px) {
  return new JointReprojection(nominal, sample, sigma_px);
}

}  // namespace internal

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
  // Backlash is fitted only from samples that say which side each joint was driven toward.
  const bool approach_known =
      !train.empty() && std::all_of(train.begin(), train.end(),
                                    [n](const Sample& s) { return s.approach.size() == n; });
  std::vector<double> backlash(static_cast<size_t>(n), 0.0);
  const Eigen::VectorXd camera_information = CameraPriorSigmaVector().cwiseInverse();
  const Eigen::VectorXd arm_information = ArmPriorSigmaVector(n).cwiseInverse();
  std::unique_ptr<ceres::Problem> problem;
  auto solve = [&](double scale_px, bool robust) {
    problem = std::make_unique<ceres::Problem>();
    for (size_t i = 0; i < train.size(); ++i) {
      problem->AddResidualBlock(internal::CreateJointReprojection(nominal, train[i], scale_px),
                                internal::SampleLoss(options, i, robust), left, right, arm.data(),
                                compliance_.data(), backlash.data());
    }
    for (int k = 0; k < 2; ++k) {
      double* camera = k == 0 ? left : right;
      problem->AddResidualBlock(
          new ceres::NormalPrior(Eigen::MatrixXd(camera_information.asDiagonal()),
                                 Eigen::Map<const Eigen::VectorXd>(camera_prior[k], kCameraBlock)),
          nullptr, camera);
      problem->SetManifold(camera, CameraManifold());
    }
    // The base and a rigid motion of both cameras are one motion in pixels: the priors fix how
    // the fit shares it, and a proposal does not depend on the share.
    problem->AddResidualBlock(
        new ceres::NormalPrior(Eigen::MatrixXd(arm_information.asDiagonal()), arm_prior), nullptr,
        arm.data());
    problem->AddResidualBlock(
        new ceres::NormalPrior(Eigen::MatrixXd::Identity(n, n) / kCompliancePriorSigma,
                               Eigen::VectorXd::Zero(n)),
        nullptr, compliance_.data());
    if (approach_known) {
      problem->AddResidualBlock(
          new ceres::NormalPrior(Eigen::MatrixXd::Identity(n, n) / kBacklashPriorSigma,
                                 Eigen::VectorXd::Zero(n)),
          nullptr, backlash.data());
    } else if (!train.empty()) {
      problem->SetParameterBlockConstant(backlash.data());
    }
    ceres::Solver::Summary summary;
    ceres::Solve(internal::SolverOptions(options), problem.get(), &summary);
    return summary;
  };
  auto residuals = [&] {
    std::vector<double> out;
    for (const Sample& s : train) {
      const std::unique_ptr<ceres::CostFunction> cost(
          internal::CreateJointReprojection(nominal, s, 1.0));
      const double* blocks[5] = {left, right, arm.data(), compliance_.data(), backlash.data()};
      double r[4];
      if (!cost->Evaluate(blocks, r, nullptr)) continue;
      out.insert(out.end(), r, r + 4);
    }
    return out;
  };
  VGM_ASSIGN_OR_RETURN(const internal::RobustSolve solved,
                       internal::SolveWithRobustScale(options, "joint", solve, residuals));
  std::vector<const double*> blocks = {left, right, arm.data(), compliance_.data()};
  if (approach_known) blocks.push_back(backlash.data());
  covariance_ = internal::ParameterCovariance(problem.get(), blocks, solved.summary, options);
  models_.left.SetParams(left);
  models_.right.SetParams(right);
  models_.arm = ArmFromParams(nominal.arm, arm.data());
  backlash_ =
      approach_known ? Eigen::Map<const Eigen::VectorXd>(backlash.data(), n) : Eigen::VectorXd();
  detection_sigma_px_ = solved.sigma_px * std::sqrt(internal::ReducedChiSquare(solved.summary));

  std::vector<Eigen::Vector3d> p_before, p_after;
  const DhChain before(nominal.arm);
  for (const Sample& s : train) {
    p_before.push_back(before.ToolPosition(s.q));
    p_after.push_back(ModelToolPosition(LinkAngles(s)));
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
  // The miss is FK(q - backlash * approach; arm, compliance) - triangulate(uv; cameras): both
  // vary with the parameters. (A joint always approached from one side has its backlash and
  // offset known only together; the command's approach is that side, so it is their sum that
  // counts.)
  const int n = models_.arm.NumJoints();
  const std::vector<double> arm = ArmToParams(models_.arm);
  const int lag = static_cast<int>(backlash_.size());
  const int total = 2 * kCameraBlock + static_cast<int>(arm.size()) + n + lag;
  if (covariance_.rows() != total) return Eigen::Matrix3d::Zero();
  const auto jl = internal::TriangulationJacobian(models_.left, models_.right, true, kCameraBlock,
                                                  proposal.uv_left, proposal.uv_right);
  const auto jr = internal::TriangulationJacobian(models_.left, models_.right, false, kCameraBlock,
                                                  proposal.uv_left, proposal.uv_right);
  if (!jl || !jr) return Eigen::Matrix3d::Zero();
  const Eigen::VectorXd approach =
      proposal.approach.size() == n ? proposal.approach : Eigen::VectorXd::Zero(n);
  const Eigen::VectorXd q =
      lag == n ? Eigen::VectorXd(proposal.q - backlash_.cwiseProduct(approach)) : proposal.q;
  Eigen::Vector3d p;
  Eigen::Matrix3Xd ja(3, static_cast<int>(arm.size()) + 2 * n);
  DhToolPositionCompliantJacobian(n, arm.data(), compliance_.data(), q.data(), kGravity_Rover,
                                  p.data(), ja.data(), ja.col(static_cast<int>(arm.size())).data(),
                                  ja.col(static_cast<int>(arm.size()) + n).data());
  // The backlash moves the links by -approach.
  for (int i = 0; i < n; ++i) ja.col(static_cast<int>(arm.size()) + n + i) *= -approach[i];
  Eigen::MatrixXd jacobian(3, total);
  jacobian << -*jl, -*jr, ja.leftCols(total - 2 * kCameraBlock);
  return jacobian * covariance_ * jacobian.transpose();
}

ModelFiles JointAlgorithm::StandardFiles() const {
  nlohmann::json j;
  j["compliance_rad_per_m"] = compliance_;
  j["gravity_Rover"] = {kGravity_Rover[0], kGravity_Rover[1], kGravity_Rover[2]};
  // Empty when the training samples did not record their approach.
  j["backlash_rad"] = std::vector<double>(backlash_.data(), backlash_.data() + backlash_.size());
  return {{"left.cahvore", FormatCameraModel(models_.left)},
          {"right.cahvore", FormatCameraModel(models_.right)},
          {"arm.json", FormatArmModel(models_.arm)},
          {"compliance.json", j.dump(2) + "\n"}};
}

}  // namespace vgm
