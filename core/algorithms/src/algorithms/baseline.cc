// The straightforward HIPS and DHTune that docs/results.md compares vgm's against.
#include "vgm/algorithms/baseline.h"

#include <ceres/ceres.h>
#include <ceres/dynamic_autodiff_cost_function.h>

#include <memory>
#include <numeric>

#include "algorithms/camera_cost.h"
#include "algorithms/ceres_fit.h"
#include "vgm/arm/dh_template.h"
#include "vgm/camera/model_io.h"
#include "vgm/stereo/triangulate.h"

namespace vgm {
namespace {

// Whatever the solver returns is taken, as a straightforward implementation would, unless it
// is unusable.
Status Solve(ceres::Problem* problem, const FitOptions& options, const std::string& what) {
  ceres::Solver::Summary summary;
  ceres::Solve(internal::SolverOptions(options), problem, &summary);
  FitOptions usable = options;
  usable.require_convergence = false;
  return internal::CheckConverged(summary, what, usable);
}

// One camera refit by plain least squares (pixels unweighted), every block its kind has free.
Status FitCameraPlain(const std::vector<Eigen::Vector3d>& points,
                      const std::vector<Eigen::Vector2d>& pixels, const FitOptions& options,
                      const std::string& what, CameraModel* camera) {
  if (points.empty()) return Status::Ok();
  double params[kMaxCameraParams];
  camera->ToParams(params);
  double* blocks[internal::kBlocks];
  for (int b = 0; b < internal::kBlocks; ++b) blocks[b] = params + 3 * b;
  ceres::Problem problem;
  for (size_t i = 0; i < points.size(); ++i) {
    problem.AddResidualBlock(internal::HipsReprojection::Create(camera->kind, camera->linearity,
                                                                points[i], pixels[i], 1.0),
                             nullptr, blocks[0], blocks[1], blocks[2], blocks[3], blocks[4],
                             blocks[5], blocks[6]);
  }
  for (int b = internal::UsedCameraBlocks(camera->kind); b < internal::kBlocks; ++b) {
    problem.SetParameterBlockConstant(blocks[b]);
  }
  problem.SetManifold(blocks[1], new ceres::SphereManifold<3>());  // A is a unit vector
  if (internal::UsedCameraBlocks(camera->kind) > 4) {
    problem.SetManifold(blocks[4], new ceres::SphereManifold<3>());  // so is O
  }
  VGM_RETURN_IF_ERROR(Solve(&problem, options, what));
  camera->SetParams(params);
  return Status::Ok();
}

// The arm's fiducial at the sample's joints less the nominal cameras' triangulated one (m).
struct WorkspaceMismatch {
  WorkspaceMismatch(int num_joints, const Eigen::VectorXd& q, const Eigen::Vector3d& p_Rover)
      : num_joints_(num_joints), q_(q.data(), q.data() + q.size()), p_Rover_(p_Rover) {}

  template <typename T>
  bool operator()(T const* const* params, T* residual) const {
    T p[3];
    DhToolPosition(num_joints_, params[0], q_.data(), p);
    for (int k = 0; k < 3; ++k) residual[k] = p[k] - p_Rover_[k];
    return true;
  }

  static ceres::CostFunction* Create(int num_joints, const Eigen::VectorXd& q,
                                     const Eigen::Vector3d& p_Rover) {
    auto* cost = new ceres::DynamicAutoDiffCostFunction<WorkspaceMismatch, 8>(
        new WorkspaceMismatch(num_joints, q, p_Rover));
    cost->AddParameterBlock(NumArmParams(num_joints));
    cost->SetNumResiduals(3);
    return cost;
  }

  int num_joints_;
  std::vector<double> q_;
  Eigen::Vector3d p_Rover_;
};

// The report every plain fit gives: its residual before and after, nothing down-weighted.
FitReport PlainReport(const std::string& name, size_t samples, const std::string& unit,
                      double before, double after) {
  FitReport report;
  report.algorithm = name;
  report.sample_count = static_cast<int>(samples);
  report.residual_unit = unit;
  report.residual_before = before;
  report.residual_after = after;
  report.robust_scale_source = "none (plain least squares)";
  report.prediction_scale_source = "not calibrated (a straightforward implementation)";
  return report;
}

}  // namespace

Status PlainHipsAlgorithm::FitModel(const NominalSystem& nominal, const std::vector<Sample>& train,
                                    const FitOptions& options) {
  models_ = nominal;
  SetTrainingPoses(nominal, train, options);
  const internal::CameraSamples data = internal::NominalFiducialPixels(nominal, train);
  const std::vector<Eigen::Vector3d>& points = data.points;
  VGM_RETURN_IF_ERROR(
      FitCameraPlain(points, data.left_px, options, "plain HIPS left camera", &models_.left));
  VGM_RETURN_IF_ERROR(
      FitCameraPlain(points, data.right_px, options, "plain HIPS right camera", &models_.right));
  report_ = PlainReport(Name(), train.size(), "px", RmsReprojection(nominal, points, train),
                        RmsReprojection(models_, points, train));
  return Status::Ok();
}

ModelFiles PlainHipsAlgorithm::StandardFiles() const {
  return {{"left.cahvore", FormatCameraModel(models_.left)},
          {"right.cahvore", FormatCameraModel(models_.right)}};
}

Status PlainDhTuneAlgorithm::FitModel(const NominalSystem& nominal,
                                      const std::vector<Sample>& train, const FitOptions& options) {
  models_ = nominal;
  SetTrainingPoses(nominal, train, options);
  const int n = nominal.arm.NumJoints();
  std::vector<double> params = ArmToParams(nominal.arm);
  std::vector<Eigen::Vector3d> p_stereo_Rover;
  for (size_t i = 0; i < train.size(); ++i) {
    const auto point =
        Triangulate(nominal.left, nominal.right, train[i].uv_left, train[i].uv_right, 0.0);
    if (!point.ok()) {
      return point.status().WithContext("plain DHTune: training row " + std::to_string(i));
    }
    p_stereo_Rover.push_back(point->p_Rover);
  }
  auto rms_mm = [&](const ArmModel& arm) {
    const DhChain chain(arm);
    double sum = 0;
    for (size_t i = 0; i < train.size(); ++i)
      sum += (chain.ToolPosition(train[i].q) - p_stereo_Rover[i]).squaredNorm();
    return train.empty() ? 0.0 : 1000 * std::sqrt(sum / static_cast<double>(train.size()));
  };
  if (!train.empty()) {
    ceres::Problem problem;
    for (size_t i = 0; i < train.size(); ++i) {
      problem.AddResidualBlock(WorkspaceMismatch::Create(n, train[i].q, p_stereo_Rover[i]), nullptr,
                               params.data());
    }
    std::vector<int> base(kArmBaseParams);
    std::iota(base.begin(), base.end(), 0);
    problem.SetManifold(params.data(),
                        new ceres::SubsetManifold(static_cast<int>(params.size()), base));
    VGM_RETURN_IF_ERROR(Solve(&problem, options, "plain DHTune"));
  }
  models_.arm = ArmFromParams(nominal.arm, params.data());
  report_ = PlainReport(Name(), train.size(), "mm", rms_mm(nominal.arm), rms_mm(models_.arm));
  return Status::Ok();
}

ModelFiles PlainDhTuneAlgorithm::StandardFiles() const {
  return {{"arm.json", FormatArmModel(models_.arm)}};
}

const std::vector<std::string>& BaselineAlgorithms() {
  static const std::vector<std::string> names = {"hips-plain", "dhtune-plain"};
  return names;
}

}  // namespace vgm
