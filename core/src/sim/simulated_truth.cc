#include "vgm/sim/simulated_truth.h"

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "vgm/camera/model_io.h"
#include "vgm/camera/projection.h"
#include "vgm/io/csv.h"
#include "vgm/io/text.h"

namespace vgm {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// A magnitude drawn uniformly from [lo, hi] with a random sign.
double Signed(std::mt19937_64& rng, double lo, double hi) {
  const double size = std::uniform_real_distribution<double>(lo, hi)(rng);
  return std::bernoulli_distribution(0.5)(rng) ? size : -size;
}

Eigen::Vector3d RandomUnit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d v(n(rng), n(rng), n(rng));
  return v.normalized();
}

// Moves a camera rigidly: rotation R about the point `pivot`, then a shift.
void MoveCamera(const Eigen::Matrix3d& r, const Eigen::Vector3d& pivot,
                const Eigen::Vector3d& shift, CameraModel* camera) {
  camera->c = pivot + r * (camera->c - pivot) + shift;
  camera->a = r * camera->a;
  camera->h = r * camera->h;
  camera->v = r * camera->v;
  camera->o = r * camera->o;
}

// Changes focal length (scale) and principal point (px) while keeping the image axes.
void ChangeIntrinsics(double focal_scale, const Eigen::Vector2d& dpp, CameraModel* camera) {
  const double hc = camera->Hc(), vc = camera->Vc();
  const Eigen::Vector3d hs_hp = camera->h - hc * camera->a;
  const Eigen::Vector3d vs_vp = camera->v - vc * camera->a;
  camera->h = focal_scale * hs_hp + (hc + dpp.x()) * camera->a;
  camera->v = focal_scale * vs_vp + (vc + dpp.y()) * camera->a;
}

}  // namespace

const std::vector<std::string>& ErrorSources::Names() {
  static const std::vector<std::string> names = {
      "camera", "mount",    "joint_offsets", "link_lengths", "twists",   "base",
      "droop",  "backlash", "quantization",  "trajectory",   "detection"};
  return names;
}

namespace {
bool* Field(ErrorSources* s, const std::string& name) {
  bool* fields[] = {&s->camera,       &s->mount,      &s->joint_offsets, &s->link_lengths,
                    &s->twists,       &s->base,       &s->droop,         &s->backlash,
                    &s->quantization, &s->trajectory, &s->detection};
  const auto& names = ErrorSources::Names();
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return fields[i];
  }
  return nullptr;
}
}  // namespace

StatusOr<ErrorSources> ErrorSources::Parse(const std::string& list) {
  ErrorSources sources;
  if (list == "all") return sources;
  for (const std::string& name : Names()) *Field(&sources, name) = false;
  if (list == "none") return sources;
  for (auto token : Split(list, ',')) {
    const std::string name(Trim(token));
    bool* field = Field(&sources, name);
    if (field == nullptr) {
      std::string known;
      for (const auto& n : Names()) known += (known.empty() ? "" : ", ") + n;
      return InvalidInput("--errors: unknown error source '" + name + "' (all, none, or " + known +
                          ")");
    }
    *field = true;
  }
  return sources;
}

std::string ErrorSources::ToString() const {
  std::string out;
  ErrorSources copy = *this;
  for (const std::string& name : Names()) {
    if (*Field(&copy, name)) out += (out.empty() ? "" : ",") + name;
  }
  return out.empty() ? "none" : out;
}

SimulatedTruth::SimulatedTruth(NominalSystem nominal, NominalSystem truth,
                               TruthParameters parameters, ErrorSources sources)
    : nominal_(std::move(nominal)),
      truth_(std::move(truth)),
      parameters_(parameters),
      sources_(sources),
      true_chain_(truth_.arm),
      stow_(DhChain(nominal_.arm).MidRange()) {}

SimulatedTruth SimulatedTruth::Draw(const NominalSystem& nominal, const ErrorSources& sources,
                                    uint64_t seed) {
  std::mt19937_64 rng(seed);
  NominalSystem truth = nominal;
  // Draw every quantity whether or not its source is on, so that switching one source does not
  // change the others' values for the same seed.
  const double mount_angle = std::uniform_real_distribution<double>(0.2, 0.5)(rng) * kDeg;
  const Eigen::Vector3d mount_axis = RandomUnit(rng);
  const Eigen::Vector3d mount_shift =
      std::uniform_real_distribution<double>(0.002, 0.005)(rng) * RandomUnit(rng);
  const double focal_common = 1.0 + Signed(rng, 0.002, 0.004);
  const Eigen::Vector2d pp_common(Signed(rng, 1.0, 3.0), Signed(rng, 1.0, 3.0));
  if (sources.mount) {
    const Eigen::Vector3d pivot = 0.5 * (truth.left.c + truth.right.c);
    const Eigen::Matrix3d r = Eigen::AngleAxisd(mount_angle, mount_axis).toRotationMatrix();
    MoveCamera(r, pivot, mount_shift, &truth.left);
    MoveCamera(r, pivot, mount_shift, &truth.right);
  }
  for (CameraModel* camera : {&truth.left, &truth.right}) {
    // Mostly common to the pair, with a small left/right difference.
    const double focal = focal_common * (1.0 + Signed(rng, 0.0, 0.0003));
    const Eigen::Vector2d pp =
        pp_common + Eigen::Vector2d(Signed(rng, 0.0, 0.2), Signed(rng, 0.0, 0.2));
    const double point_angle = std::uniform_real_distribution<double>(0.0, 0.03)(rng) * kDeg;
    const Eigen::Vector3d point_axis = RandomUnit(rng);
    const Eigen::Vector3d c_shift =
        std::uniform_real_distribution<double>(0.0, 0.0003)(rng) * RandomUnit(rng);
    const Eigen::Vector3d dr(0.0, Signed(rng, 0.0, 0.001), Signed(rng, 0.0, 0.0003));
    const Eigen::Vector3d de(std::uniform_real_distribution<double>(0.0, 0.0005)(rng), 0.0, 0.0);
    if (!sources.camera) continue;
    ChangeIntrinsics(focal, pp, camera);
    MoveCamera(Eigen::AngleAxisd(point_angle, point_axis).toRotationMatrix(), camera->c, c_shift,
               camera);
    if (camera->kind != CameraModelKind::kCahv) camera->r += dr;
    if (camera->kind == CameraModelKind::kCahvore) camera->e += de;
  }

  for (DhJoint& j : truth.arm.joints) {
    const double offset = Signed(rng, 0.3, 0.6) * kDeg;
    const double da = Signed(rng, 0.002, 0.004);
    const double dd = Signed(rng, 0.002, 0.004);
    const double dalpha = std::uniform_real_distribution<double>(-0.2, 0.2)(rng) * kDeg;
    if (sources.joint_offsets) j.theta_offset += offset;
    if (sources.link_lengths) {
      if (j.a != 0.0) j.a += da;
      if (j.d != 0.0) j.d += dd;
    }
    if (sources.twists) j.alpha += dalpha;
  }
  const Eigen::Vector3d base_shift(std::uniform_real_distribution<double>(-0.003, 0.003)(rng),
                                   std::uniform_real_distribution<double>(-0.003, 0.003)(rng),
                                   std::uniform_real_distribution<double>(-0.003, 0.003)(rng));
  if (sources.base) truth.arm.base_xyz += base_shift;

  TruthParameters p;
  // Up to ~1 mrad at full reach: the lever arm is at most the sum of the link lengths.
  double reach = truth.arm.p_LastTool.norm();
  for (const DhJoint& j : truth.arm.joints) reach += std::abs(j.a) + std::abs(j.d);
  p.droop_rad_per_m = sources.droop ? 1e-3 / reach : 0.0;
  p.backlash_rad = sources.backlash ? 0.1 * kDeg : 0.0;  // a +-0.05 deg deadband
  p.encoder_step_rad = sources.quantization ? 0.005 * kDeg : 0.0;
  p.trajectory_error_max_rad = sources.trajectory ? 0.3 * kDeg : 0.0;
  p.trajectory_error_probability = sources.trajectory ? 0.1 : 0.0;
  p.detection_sigma_px = sources.detection ? 0.02 : 0.0;
  p.detection_quantum_px = sources.detection ? 0.1 : 0.0;
  return SimulatedTruth(nominal, truth, p, sources);
}

Execution SimulatedTruth::Settle(const Eigen::VectorXd& q_motor) const {
  Eigen::VectorXd approach(q_motor.size());
  for (int i = 0; i < q_motor.size(); ++i) {
    approach[i] = q_motor[i] > stow_[i] ? 1.0 : (q_motor[i] < stow_[i] ? -1.0 : 0.0);
  }
  return Settle(q_motor, approach);
}

Execution SimulatedTruth::Settle(const Eigen::VectorXd& q_motor,
                                 const Eigen::VectorXd& approach) const {
  VGM_CHECK(approach.size() == q_motor.size());
  Execution out;
  out.q_motor = q_motor;
  const double step = parameters_.encoder_step_rad;
  out.q_reported = step > 0 ? Eigen::VectorXd((q_motor / step).array().round() * step) : q_motor;
  // Backlash: the links lag the servo by half the deadband on the side they were driven from.
  Eigen::VectorXd q = q_motor;
  for (int i = 0; i < q.size(); ++i) q[i] -= 0.5 * parameters_.backlash_rad * approach[i];
  // Droop: each joint yields by its compliance times the gravity torque of a mass at the tool;
  // J_i . g is that torque's lever arm. A fixed point: the deflection changes the pose.
  Eigen::VectorXd q_link = q;
  for (int iteration = 0; iteration < 4 && parameters_.droop_rad_per_m > 0; ++iteration) {
    const Eigen::Matrix3Xd jacobian = true_chain_.ToolJacobian(q_link);
    q_link = q + parameters_.droop_rad_per_m * (jacobian.transpose() * parameters_.gravity_Rover);
  }
  out.q_link = q_link;
  out.p_Rover = true_chain_.ToolPosition(q_link);
  return out;
}

Execution SimulatedTruth::Execute(const Eigen::VectorXd& q_command, std::mt19937_64& rng) const {
  Eigen::VectorXd q_motor = q_command;
  // Drawn every time, so the random stream does not depend on which sources are on.
  const bool error = std::bernoulli_distribution(0.1)(rng);
  const int joint =
      std::uniform_int_distribution<int>(0, static_cast<int>(q_command.size()) - 1)(rng);
  const double size = std::uniform_real_distribution<double>(-1.0, 1.0)(rng);
  if (error && parameters_.trajectory_error_probability > 0) {
    q_motor[joint] += size * parameters_.trajectory_error_max_rad;
  }
  return Settle(q_motor);
}

StatusOr<Sample> SimulatedTruth::Observe(const Execution& execution, std::mt19937_64& rng,
                                         double margin_px) const {
  Sample sample;
  sample.q = execution.q_reported;
  std::normal_distribution<double> noise(0.0, 1.0);
  const CameraModel* cameras[2] = {&truth_.left, &truth_.right};
  Eigen::Vector2d* outputs[2] = {&sample.uv_left, &sample.uv_right};
  for (int k = 0; k < 2; ++k) {
    VGM_ASSIGN_OR_RETURN(Eigen::Vector2d uv, ProjectToPixel(*cameras[k], execution.p_Rover));
    const Eigen::Vector2d n(noise(rng), noise(rng));
    if (uv.x() < margin_px - 0.5 || uv.y() < margin_px - 0.5 ||
        uv.x() > cameras[k]->width - 0.5 - margin_px ||
        uv.y() > cameras[k]->height - 0.5 - margin_px) {
      return NoSolution(std::string("the fiducial is not in the ") + (k ? "right" : "left") +
                        " image with a " + FormatDouble(margin_px) + " px margin");
    }
    uv += parameters_.detection_sigma_px * n;
    const double quantum = parameters_.detection_quantum_px;
    if (quantum > 0) uv = (uv / quantum).array().round() * quantum;
    *outputs[k] = uv;
  }
  return sample;
}

StatusOr<Eigen::VectorXd> SimulatedTruth::SolveTrue(const Eigen::Vector3d& p_Rover,
                                                    const Eigen::VectorXd& q_reference) const {
  // The true DH arm, corrected for what it does not hold (backlash, droop).
  return true_chain_.SolveActualPosition(
      p_Rover, q_reference, [this](const Eigen::VectorXd& q) { return Settle(q).p_Rover; });
}

Status SimulatedTruth::Write(const std::string& dir) const {
  VGM_RETURN_IF_ERROR(MakeDirectories(dir));
  VGM_RETURN_IF_ERROR(WriteCameraModel(truth_.left, dir + "/left.cahvore"));
  VGM_RETURN_IF_ERROR(WriteCameraModel(truth_.right, dir + "/right.cahvore"));
  VGM_RETURN_IF_ERROR(WriteTextFile(dir + "/arm.json", FormatArmModel(truth_.arm)));
  nlohmann::json j;
  j["error_sources"] = sources_.ToString();
  j["droop_rad_per_m"] = parameters_.droop_rad_per_m;
  j["backlash_rad"] = parameters_.backlash_rad;
  j["encoder_step_rad"] = parameters_.encoder_step_rad;
  j["trajectory_error_max_rad"] = parameters_.trajectory_error_max_rad;
  j["trajectory_error_probability"] = parameters_.trajectory_error_probability;
  j["detection_sigma_px"] = parameters_.detection_sigma_px;
  j["detection_quantum_px"] = parameters_.detection_quantum_px;
  j["gravity_Rover"] = {parameters_.gravity_Rover.x(), parameters_.gravity_Rover.y(),
                        parameters_.gravity_Rover.z()};
  return WriteTextFile(dir + "/truth.json", j.dump(2) + "\n");
}

StatusOr<SimulatedTruth> SimulatedTruth::Read(const std::string& dataset_dir) {
  VGM_ASSIGN_OR_RETURN(NominalSystem nominal, ReadNominalSystem(dataset_dir));
  VGM_ASSIGN_OR_RETURN(NominalSystem truth, ReadNominalSystem(dataset_dir + "/truth"));
  const std::string path = dataset_dir + "/truth/truth.json";
  const auto text = ReadFile(path);
  if (!text) return InvalidInput(path + ": cannot read");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(*text);
    TruthParameters p;
    p.droop_rad_per_m = j.at("droop_rad_per_m").get<double>();
    p.backlash_rad = j.at("backlash_rad").get<double>();
    p.encoder_step_rad = j.at("encoder_step_rad").get<double>();
    p.trajectory_error_max_rad = j.at("trajectory_error_max_rad").get<double>();
    p.trajectory_error_probability = j.at("trajectory_error_probability").get<double>();
    p.detection_sigma_px = j.at("detection_sigma_px").get<double>();
    p.detection_quantum_px = j.at("detection_quantum_px").get<double>();
    const auto g = j.at("gravity_Rover").get<std::vector<double>>();
    if (g.size() != 3) return InvalidInput(path + ": field 'gravity_Rover': expected 3 numbers");
    p.gravity_Rover = {g[0], g[1], g[2]};
    VGM_ASSIGN_OR_RETURN(const ErrorSources sources,
                         ErrorSources::Parse(j.at("error_sources").get<std::string>()));
    return SimulatedTruth(std::move(nominal), std::move(truth), p, sources);
  } catch (const nlohmann::json::exception& e) {
    return InvalidInput(path + ": " + e.what());
  }
}

StatusOr<std::optional<DatasetTruth>> ReadDatasetTruth(const std::string& dataset_dir,
                                                       size_t test_count) {
  if (!std::filesystem::exists(dataset_dir + "/truth")) return std::optional<DatasetTruth>();
  VGM_ASSIGN_OR_RETURN(SimulatedTruth model, SimulatedTruth::Read(dataset_dir));
  const std::string path = dataset_dir + "/truth/test_truth.csv";
  const auto text = ReadFile(path);
  if (!text) return InvalidInput(path + ": cannot read");
  VGM_ASSIGN_OR_RETURN(const CsvTable table, ParseCsv(*text, path, {"x", "y", "z"}));
  if (table.rows.size() != test_count) {
    return InvalidInput(path + ": " + std::to_string(table.rows.size()) + " rows for " +
                        std::to_string(test_count) + " test samples");
  }
  DatasetTruth truth{std::move(model), {}};
  for (const auto& row : table.rows) truth.p_test_Rover.emplace_back(row[0], row[1], row[2]);
  return std::optional<DatasetTruth>(std::move(truth));
}

}  // namespace vgm
