// arm.json (docs/interfaces.md §3). Every field is checked; errors name the file and the field.
#include <cmath>
#include <nlohmann/json.hpp>

#include "vgm/arm/dh_chain.h"
#include "vgm/io/text.h"

namespace vgm {
namespace {

using nlohmann::json;

class JsonReader {
 public:
  explicit JsonReader(std::string source) : source_(std::move(source)) {}

  Status Error(const std::string& path, const std::string& message) const {
    return InvalidInput(source_ + ": field '" + path + "': " + message);
  }

  StatusOr<const json*> Member(const json& object, const std::string& path, const char* key,
                               bool required = true) const {
    if (!object.is_object()) return Error(path, "expected an object");
    auto it = object.find(key);
    if (it == object.end()) {
      if (!required) return static_cast<const json*>(nullptr);
      return Error(Join(path, key), "missing");
    }
    return &*it;
  }

  StatusOr<double> Number(const json& object, const std::string& path, const char* key) const {
    VGM_ASSIGN_OR_RETURN(const json* value, Member(object, path, key));
    return NumberValue(*value, Join(path, key));
  }

  StatusOr<double> NumberValue(const json& value, const std::string& path) const {
    if (!value.is_number()) return Error(path, "expected a number, got " + value.dump());
    const double x = value.get<double>();
    if (!std::isfinite(x)) return Error(path, "not finite");
    return x;
  }

  StatusOr<Eigen::Vector3d> Vector3(const json& object, const std::string& path,
                                    const char* key) const {
    VGM_ASSIGN_OR_RETURN(const json* value, Member(object, path, key));
    const std::string here = Join(path, key);
    if (!value->is_array() || value->size() != 3) {
      return Error(here, "expected an array of 3 numbers, got " + value->dump());
    }
    Eigen::Vector3d out;
    for (int i = 0; i < 3; ++i) {
      VGM_ASSIGN_OR_RETURN(out[i], NumberValue((*value)[i], here + "[" + std::to_string(i) + "]"));
    }
    return out;
  }

  StatusOr<std::string> String(const json& object, const std::string& path, const char* key,
                               bool required) const {
    VGM_ASSIGN_OR_RETURN(const json* value, Member(object, path, key, required));
    if (value == nullptr) return std::string();
    if (!value->is_string()) return Error(Join(path, key), "expected a string");
    return value->get<std::string>();
  }

  static std::string Join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

 private:
  std::string source_;
};

}  // namespace

StatusOr<ArmModel> ParseArmModel(const std::string& text, const std::string& source) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::exception& e) {  // a syntax error, or a number out of range
    return InvalidInput(source + ": not valid JSON: " + e.what());
  }
  JsonReader reader(source);
  if (!root.is_object()) return reader.Error("", "the top level must be an object");
  ArmModel arm;
  VGM_ASSIGN_OR_RETURN(arm.name, reader.String(root, "", "name", false));
  VGM_ASSIGN_OR_RETURN(const std::string convention, reader.String(root, "", "convention", false));
  if (!convention.empty() && convention != "standard-dh") {
    return reader.Error("convention", "'" + convention + "' is not supported (standard-dh only)");
  }
  VGM_ASSIGN_OR_RETURN(const json* units, reader.Member(root, "", "units", false));
  if (units != nullptr) {
    VGM_ASSIGN_OR_RETURN(const std::string length, reader.String(*units, "units", "length", false));
    VGM_ASSIGN_OR_RETURN(const std::string angle, reader.String(*units, "units", "angle", false));
    if (!length.empty() && length != "m") return reader.Error("units.length", "must be \"m\"");
    if (!angle.empty() && angle != "rad") return reader.Error("units.angle", "must be \"rad\"");
  }

  VGM_ASSIGN_OR_RETURN(const json* base, reader.Member(root, "", "base"));
  VGM_ASSIGN_OR_RETURN(arm.base_xyz, reader.Vector3(*base, "base", "xyz"));
  VGM_ASSIGN_OR_RETURN(arm.base_rpy, reader.Vector3(*base, "base", "rpy"));

  VGM_ASSIGN_OR_RETURN(const json* joints, reader.Member(root, "", "joints"));
  if (!joints->is_array()) return reader.Error("joints", "expected an array");
  if (joints->size() < kMinJoints || joints->size() > kMaxJoints) {
    return reader.Error("joints", "an arm has " + std::to_string(kMinJoints) + " to " +
                                      std::to_string(kMaxJoints) + " joints, got " +
                                      std::to_string(joints->size()));
  }
  for (size_t i = 0; i < joints->size(); ++i) {
    const json& j = (*joints)[i];
    const std::string path = "joints[" + std::to_string(i) + "]";
    DhJoint joint;
    VGM_ASSIGN_OR_RETURN(joint.name, reader.String(j, path, "name", false));
    if (joint.name.empty()) joint.name = "joint" + std::to_string(i + 1);
    VGM_ASSIGN_OR_RETURN(joint.a, reader.Number(j, path, "a"));
    VGM_ASSIGN_OR_RETURN(joint.alpha, reader.Number(j, path, "alpha"));
    VGM_ASSIGN_OR_RETURN(joint.d, reader.Number(j, path, "d"));
    VGM_ASSIGN_OR_RETURN(joint.theta_offset, reader.Number(j, path, "theta_offset"));
    VGM_ASSIGN_OR_RETURN(joint.min, reader.Number(j, path, "min"));
    VGM_ASSIGN_OR_RETURN(joint.max, reader.Number(j, path, "max"));
    if (!(joint.min < joint.max)) {
      return reader.Error(path, "min (" + FormatDouble(joint.min) + ") must be below max (" +
                                    FormatDouble(joint.max) + ")");
    }
    arm.joints.push_back(joint);
  }

  VGM_ASSIGN_OR_RETURN(const json* tool, reader.Member(root, "", "tool"));
  VGM_ASSIGN_OR_RETURN(arm.p_LastTool, reader.Vector3(*tool, "tool", "xyz"));
  VGM_ASSIGN_OR_RETURN(const json* normal, reader.Member(*tool, "tool", "normal", false));
  if (normal != nullptr) {
    VGM_ASSIGN_OR_RETURN(const Eigen::Vector3d n, reader.Vector3(*tool, "tool", "normal"));
    if (!(std::abs(n.norm() - 1.0) <= 1e-6)) {
      return reader.Error("tool.normal", "not a unit vector (length " + FormatDouble(n.norm()) +
                                             ", allowed 1 +- 1e-6)");
    }
    arm.tool_normal = n;
  } else if (arm.p_LastTool.norm() < 1e-6) {
    // docs/interfaces.md §6 takes the fiducial's normal from the tool offset when none is given.
    return reader.Error("tool.normal",
                        "missing, and tool.xyz is at the last link origin, so the "
                        "fiducial plate has no direction");
  }
  return arm;
}

StatusOr<ArmModel> ReadArmModel(const std::string& path) {
  const auto text = ReadFile(path);
  if (!text) return InvalidInput(path + ": cannot read the arm model file");
  return ParseArmModel(*text, path);
}

std::string FormatArmModel(const ArmModel& arm) {
  auto vec = [](const Eigen::Vector3d& v) { return json::array({v[0], v[1], v[2]}); };
  json root;
  root["name"] = arm.name;
  root["convention"] = "standard-dh";
  root["units"] = {{"length", "m"}, {"angle", "rad"}};
  root["base"] = {{"xyz", vec(arm.base_xyz)}, {"rpy", vec(arm.base_rpy)}};
  root["joints"] = json::array();
  for (const DhJoint& j : arm.joints) {
    root["joints"].push_back({{"name", j.name},
                              {"a", j.a},
                              {"alpha", j.alpha},
                              {"d", j.d},
                              {"theta_offset", j.theta_offset},
                              {"min", j.min},
                              {"max", j.max}});
  }
  root["tool"] = {{"xyz", vec(arm.p_LastTool)}};
  if (arm.tool_normal) root["tool"]["normal"] = vec(*arm.tool_normal);
  return root.dump(2) + "\n";
}

}  // namespace vgm
