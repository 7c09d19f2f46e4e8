#include "vgm/sim/simulated_truth.h"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "vgm/camera/model_io.h"
#include "vgm/camera/projection.h"
#include "vgm/imaging/fiducial.h"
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
      return InvalidInput("unknown error source '" + name + "' (all, none, or " + known + ")");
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

StatusOr<ErrorForms> ErrorForms::Parse(const std::string& list) {
  ErrorForms forms;
  if (list == "default" || list.empty()) return forms;
  for (auto token : Split(list, ',')) {
    const std::string item(Trim(token));
    const size_t eq = item.find('=');
    const std::string key = item.substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : item.substr(eq + 1);
    auto expect = [&](std::initializer_list<const char*> allowed) -> Status {
      std::string names;
      for (const char* a : allowed) {
        if (value == a) return Status::Ok();
        names += (names.empty() ? "" : "|") + std::string(a);
      }
      return InvalidInput("error form " + key + "=" + value + " is not one of " + names);
    };
    if (key == "droop") {
      VGM_RETURN_IF_ERROR(expect({"joint", "payload", "bending"}));
      forms.droop = value;
    } else if (key == "backlash") {
      VGM_RETURN_IF_ERROR(expect({"deadband", "hysteresis"}));
      forms.backlash = value;
    } else if (key == "scale") {
      char* end = nullptr;
      const double x = std::strtod(value.c_str(), &end);
      if (value.empty() || *end != '\0' || !(x > 0) || x > 4) {
        return InvalidInput("error form scale=" + value + " is not a number in (0, 4]");
      }
      forms.scale = x;
    } else if ((key == "thermal" || key == "bar_flex" || key == "detection_bias") &&
               eq == std::string::npos) {
      (key == "thermal"    ? forms.thermal
       : key == "bar_flex" ? forms.bar_flex
                           : forms.detection_bias) = true;
    } else {
      return InvalidInput("unknown error form '" + item +
                          "' (droop=joint|payload|bending, backlash=deadband|hysteresis, "
                          "thermal, bar_flex, detection_bias, scale=X)");
    }
  }
  return forms;
}

std::string ErrorForms::ToString() const {
  std::string out = "droop=" + droop + ",backlash=" + backlash;
  if (thermal) out += ",thermal";
  if (bar_flex) out += ",bar_flex";
  if (detection_bias) out += ",detection_bias";
  return out + ",scale=" + FormatDouble(scale);
}

SimulatedTruth::SimulatedTruth(NominalSystem nominal, NominalSystem truth,
                               TruthParameters parameters, ErrorSources sources)
    : nominal_(std::move(nominal)),
      truth_(std::move(truth)),
      parameters_(parameters),
      sources_(sources),
      true_chain_(truth_.arm),
      stow_(DhChain(nominal_.arm).MidRange()) {
  if (parameters_.joint_factor.empty()) {
    parameters_.joint_factor.assign(static_cast<size_t>(truth_.arm.NumJoints()), 1.0);
  }
  VGM_CHECK(parameters_.joint_factor.size() == static_cast<size_t>(truth_.arm.NumJoints()));
}

SimulatedTruth SimulatedTruth::Draw(const NominalSystem& nominal, const ErrorSources& sources,
                                    uint64_t seed, const ErrorForms& forms) {
  std::mt19937_64 rng(seed);
  const double k = forms.scale;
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
    const Eigen::Matrix3d r = Eigen::AngleAxisd(k * mount_angle, mount_axis).toRotationMatrix();
    MoveCamera(r, pivot, k * mount_shift, &truth.left);
    MoveCamera(r, pivot, k * mount_shift, &truth.right);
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
    ChangeIntrinsics(1.0 + k * (focal - 1.0), k * pp, camera);
    MoveCamera(Eigen::AngleAxisd(k * point_angle, point_axis).toRotationMatrix(), camera->c,
               k * c_shift, camera);
    if (camera->kind != CameraModelKind::kCahv) camera->r += k * dr;
    if (camera->kind == CameraModelKind::kCahvore) camera->e += k * de;
  }

  for (DhJoint& j : truth.arm.joints) {
    const double offset = Signed(rng, 0.3, 0.6) * kDeg;
    const double da = Signed(rng, 0.002, 0.004);
    const double dd = Signed(rng, 0.002, 0.004);
    const double dalpha = std::uniform_real_distribution<double>(-0.2, 0.2)(rng) * kDeg;
    if (sources.joint_offsets) j.theta_offset += k * offset;
    if (sources.link_lengths) {
      if (j.a != 0.0) j.a += k * da;
      if (j.d != 0.0) j.d += k * dd;
    }
    if (sources.twists) j.alpha += k * dalpha;
  }
  const Eigen::Vector3d base_shift(std::uniform_real_distribution<double>(-0.003, 0.003)(rng),
                                   std::uniform_real_distribution<double>(-0.003, 0.003)(rng),
                                   std::uniform_real_distribution<double>(-0.003, 0.003)(rng));
  if (sources.base) truth.arm.base_xyz += k * base_shift;

  // The other forms draw from their own stream: the default forms' truths stay as they were.
  std::mt19937_64 forms_rng(seed ^ 0x5bd1e9955bd1e995ULL);
  const double delta_t = Signed(forms_rng, 40.0, 80.0);  // K from the calibration temperature
  const double flex = Signed(forms_rng, 0.05, 0.15) * kDeg;
  std::vector<double> joint_factor;
  for (int i = 0; i < nominal.arm.NumJoints(); ++i) {
    joint_factor.push_back(forms.droop == "payload"
                               ? std::uniform_real_distribution<double>(0.3, 1.7)(forms_rng)
                               : std::uniform_real_distribution<double>(0.5, 1.5)(forms_rng));
  }
  if (forms.thermal && sources.link_lengths) {
    const double expansion = 1.0 + 2.3e-5 * k * delta_t;  // aluminium
    for (DhJoint& j : truth.arm.joints) {
      j.a *= expansion;
      j.d *= expansion;
    }
    truth.arm.p_LastTool *= expansion;
  }
  if (forms.bar_flex && sources.mount) {
    // The bar bends in the vertical plane: each camera pitches about the baseline, oppositely.
    const Eigen::Vector3d axis = (truth.right.c - truth.left.c).normalized();
    const Eigen::Vector3d pivot = 0.5 * (truth.left.c + truth.right.c);
    MoveCamera(Eigen::AngleAxisd(k * flex, axis).toRotationMatrix(), pivot, Eigen::Vector3d::Zero(),
               &truth.left);
    MoveCamera(Eigen::AngleAxisd(-k * flex, axis).toRotationMatrix(), pivot,
               Eigen::Vector3d::Zero(), &truth.right);
  }

  TruthParameters p;
  p.forms = forms;
  p.joint_factor = joint_factor;
  // Up to ~1 mrad at full reach: the lever arm is at most the sum of the link lengths.
  double reach = truth.arm.p_LastTool.norm();
  for (const DhJoint& j : truth.arm.joints) reach += std::abs(j.a) + std::abs(j.d);
  p.droop_rad_per_m = sources.droop ? k * 1e-3 / reach : 0.0;
  p.backlash_rad = sources.backlash ? k * 0.1 * kDeg : 0.0;  // a +-0.05 deg deadband
  if (forms.droop == "payload") p.link_mass_per_m = 2.0;     // a 0.35 m link weighs 0.7 payloads
  // ~1 mm of sag... at full reach: the joint form's ~1 mrad times the reach.
  if (forms.droop == "bending" && sources.droop) p.bending_per_m2 = k * 1e-3 / (reach * reach);
  if (forms.backlash == "hysteresis" && sources.backlash) p.windup = k * 0.002;
  if (forms.detection_bias && sources.detection) p.detection_bias_px = 0.05;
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
  out.approach = approach;
  const double step = parameters_.encoder_step_rad;
  out.q_reported = step > 0 ? Eigen::VectorXd((q_motor / step).array().round() * step) : q_motor;
  // Backlash: the links lag the servo by half the deadband on the side they were driven from
  // (hysteresis: per-joint deadbands, and a wind-up that grows with the travel from stow).
  Eigen::VectorXd q = q_motor;
  const bool hysteresis = parameters_.forms.backlash == "hysteresis";
  for (int i = 0; i < q.size(); ++i) {
    const double width = parameters_.backlash_rad * (hysteresis ? parameters_.joint_factor[i] : 1);
    q[i] -= (0.5 * width + parameters_.windup * std::abs(q_motor[i] - stow_[i])) * approach[i];
  }
  // Droop: each joint yields under the gravity torque; a fixed point, since the deflection
  // changes the pose.
  Eigen::VectorXd q_link = q;
  if (parameters_.droop_rad_per_m > 0 && parameters_.forms.droop != "bending") {
    for (int iteration = 0; iteration < 4; ++iteration) q_link = q + DroopDeflection(q_link);
  }
  out.q_link = q_link;
  out.p_Rover = true_chain_.ToolPosition(q_link);
  if (parameters_.bending_per_m2 > 0) {
    // The links bend: the tool sags along gravity with the cube of its horizontal reach.
    const Eigen::Vector3d g = parameters_.gravity_Rover.normalized();
    Eigen::Vector3d reach = out.p_Rover - truth_.arm.base_xyz;
    reach -= reach.dot(g) * g;
    out.p_Rover += parameters_.bending_per_m2 * std::pow(reach.norm(), 3) * g;
  }
  return out;
}

Eigen::VectorXd SimulatedTruth::DroopDeflection(const Eigen::VectorXd& q) const {
  // J_i . g is the lever arm of the gravity torque on joint i of a unit mass at the point.
  Eigen::VectorXd torque = true_chain_.ToolJacobian(q).transpose() * parameters_.gravity_Rover;
  if (parameters_.forms.droop != "payload") return parameters_.droop_rad_per_m * torque;
  // The links' own masses, at the middle of each leg of the skeleton (central differences for
  // the points' Jacobians: the skeleton has no analytic one).
  const int n = static_cast<int>(q.size());
  const std::vector<Eigen::Vector3d> points = true_chain_.SkeletonPoints(q);
  std::vector<Eigen::Matrix3Xd> dp_dq(points.size(), Eigen::Matrix3Xd::Zero(3, n));
  for (int j = 0; j < n; ++j) {
    Eigen::VectorXd h = Eigen::VectorXd::Zero(n);
    h[j] = 1e-6;
    const auto plus = true_chain_.SkeletonPoints(q + h);
    const auto minus = true_chain_.SkeletonPoints(q - h);
    for (size_t k = 0; k < points.size(); ++k) dp_dq[k].col(j) = (plus[k] - minus[k]) / 2e-6;
  }
  for (size_t k = 0; k + 1 < points.size(); ++k) {
    const double mass = parameters_.link_mass_per_m * (points[k + 1] - points[k]).norm();
    torque += mass * 0.5 * (dp_dq[k] + dp_dq[k + 1]).transpose() * parameters_.gravity_Rover;
  }
  Eigen::VectorXd out(n);
  for (int i = 0; i < n; ++i) {
    out[i] = parameters_.droop_rad_per_m * parameters_.joint_factor[i] * torque[i];
  }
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
  // The controller knows which way it drove each joint last, as the samples' approach files say.
  sample.approach = execution.approach;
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
    if (parameters_.detection_bias_px > 0) {
      // Biased along the image direction of the plate's normal, growing with its tilt from the
      // line of sight (a foreshortened pattern's saddle is found slightly off).
      const Eigen::Vector3d normal = PlatePose(true_chain_, execution.q_link).linear().col(2);
      const Eigen::Vector3d sight = (cameras[k]->c - execution.p_Rover).normalized();
      const Eigen::Vector3d across = normal - normal.dot(sight) * sight;
      const auto shifted = ProjectToPixel(*cameras[k], execution.p_Rover + 0.01 * across);
      if (across.norm() > 1e-9 && shifted.ok() && (*shifted - uv).norm() > 0) {
        uv += parameters_.detection_bias_px * across.norm() * (*shifted - uv).normalized();
      }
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
  VGM_RETURN_IF_ERROR(WriteNominalSystem(truth_, dir));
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
  j["forms"] = parameters_.forms.ToString();
  j["joint_factor"] = parameters_.joint_factor;
  j["link_mass_per_m"] = parameters_.link_mass_per_m;
  j["bending_per_m2"] = parameters_.bending_per_m2;
  j["windup"] = parameters_.windup;
  j["detection_bias_px"] = parameters_.detection_bias_px;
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
    // Data sets written before the forms existed have the default ones.
    if (j.contains("forms")) {
      VGM_ASSIGN_OR_RETURN(p.forms, ErrorForms::Parse(j.at("forms").get<std::string>()));
      p.joint_factor = j.at("joint_factor").get<std::vector<double>>();
      p.link_mass_per_m = j.at("link_mass_per_m").get<double>();
      p.bending_per_m2 = j.at("bending_per_m2").get<double>();
      p.windup = j.at("windup").get<double>();
      p.detection_bias_px = j.at("detection_bias_px").get<double>();
    }
    if (p.joint_factor.empty()) p.joint_factor.assign(truth.arm.joints.size(), 1.0);
    if (p.joint_factor.size() != truth.arm.joints.size()) {
      return InvalidInput(path +
                          ": field 'joint_factor': " + std::to_string(p.joint_factor.size()) +
                          " values for " + std::to_string(truth.arm.joints.size()) + " joints");
    }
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
