#include "vgm/rover/config.h"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "vgm/common/display_text.h"
#include "vgm/io/json_fields.h"
#include "vgm/rpc/downlink_limits.h"

namespace vgm {
namespace {

using nlohmann::json;

using Fields = JsonFields;

constexpr double kIntMax = 2147483647.0;
constexpr double kInt64Max = 9.0e18;

Status ReadConfig(const json& root, const std::string& file, RoverConfig* c) {
  Fields top(root, file + ": config");
  VGM_RETURN_IF_ERROR(top.String("rover_id", &c->rover_id));
  VGM_RETURN_IF_ERROR(CheckName(top.Name("rover_id"), c->rover_id, 64));
  VGM_RETURN_IF_ERROR(top.String("listen", &c->listen));
  VGM_RETURN_IF_ERROR(ReadTlsOptions(top, "tls", true, &c->tls));
  VGM_RETURN_IF_ERROR(top.String("database", &c->database));
  VGM_RETURN_IF_ERROR(top.String("arm_model", &c->arm_model));
  VGM_RETURN_IF_ERROR(top.String("ground_public_key", &c->ground_public_key));
  VGM_RETURN_IF_ERROR(top.Number("downlink_chunk_bytes", &c->downlink_chunk_bytes,
                                 rpc::kMinChunkBytes, rpc::kMaxChunkBytes));
  if (c->arm_model.empty()) return InvalidInput(top.Name("arm_model") + ": required");
  if (c->ground_public_key.empty()) {
    return InvalidInput(top.Name("ground_public_key") +
                        ": required (the rover executes only signed plans)");
  }

  Fields modbus(top.Child("modbus"), top.Name("modbus"));
  VGM_RETURN_IF_ERROR(modbus.String("host", &c->modbus.host));
  VGM_RETURN_IF_ERROR(modbus.Number("port", &c->modbus.port, 1, 65535));
  VGM_RETURN_IF_ERROR(modbus.Number("unit_id", &c->modbus.unit_id, 0, 255));
  VGM_RETURN_IF_ERROR(
      modbus.Number("response_timeout_ms", &c->modbus.response_timeout_ms, 1, 60000));
  VGM_RETURN_IF_ERROR(modbus.Number("retries", &c->modbus.retries, 0, 10));
  VGM_RETURN_IF_ERROR(modbus.Number("reconnect_delay_ms", &c->modbus.reconnect_delay_ms, 0, 60000));
  if (!top.Has("modbus")) return InvalidInput(top.Name("modbus") + ": required");
  VGM_RETURN_IF_ERROR(modbus.Check());

  Fields camera(top.Child("camera"), top.Name("camera"));
  VGM_RETURN_IF_ERROR(camera.String("kind", &c->camera.kind));
  VGM_RETURN_IF_ERROR(camera.String("address", &c->camera.address));
  VGM_RETURN_IF_ERROR(camera.Number("timeout_ms", &c->camera.timeout_ms, 1, 600000));
  VGM_RETURN_IF_ERROR(camera.String("left", &c->camera.left));
  VGM_RETURN_IF_ERROR(camera.String("right", &c->camera.right));
  VGM_RETURN_IF_ERROR(camera.String("module", &c->camera.module));
  VGM_RETURN_IF_ERROR(camera.String("backend", &c->camera.backend));
  VGM_RETURN_IF_ERROR(ReadTlsOptions(camera, "tls", false, &c->camera.tls));
  if (!top.Has("camera")) return InvalidInput(top.Name("camera") + ": required");
  VGM_RETURN_IF_ERROR(camera.Check());
  if (c->camera.kind == "testbed") {
    if (c->camera.address.empty())
      return InvalidInput(camera.Name("address") + ": required for kind testbed");
  } else if (c->camera.kind == "video_capture") {
    if (c->camera.left.empty() || c->camera.right.empty()) {
      return InvalidInput(camera.Name("left") + ", right: required for kind video_capture");
    }
  } else {
    return InvalidInput(camera.Name("kind") + ": '" + c->camera.kind +
                        "' is not testbed or video_capture");
  }

  Fields sol(top.Child("sol"), top.Name("sol"));
  double length_s = static_cast<double>(c->sol.length_ms) / 1000.0;
  VGM_RETURN_IF_ERROR(sol.Number("length_s", &length_s, 1, 1e7));
  c->sol.length_ms = static_cast<int64_t>(length_s * 1000);
  VGM_RETURN_IF_ERROR(sol.Bool("manual", &c->sol.manual));
  VGM_RETURN_IF_ERROR(sol.Number("first_sol", &c->sol.first_sol, 0, kIntMax));
  VGM_RETURN_IF_ERROR(sol.Number("epoch_unix_ms", &c->sol.epoch_unix_ms, 0, kInt64Max));
  VGM_RETURN_IF_ERROR(sol.Check());

  FaultProtectionOptions& fp = c->fault_protection;
  Fields fault(top.Child("fault_protection"), top.Name("fault_protection"));
  VGM_RETURN_IF_ERROR(fault.Number("max_joint_step_rad", &fp.max_joint_step_rad, 1e-6, 10));
  VGM_RETURN_IF_ERROR(fault.Number("path_resolution_rad", &fp.path_resolution_rad, 1e-5, 0.5));
  VGM_RETURN_IF_ERROR(fault.Number("segment_spacing_m", &fp.segment_spacing_m, 1e-4, 1));
  VGM_RETURN_IF_ERROR(fault.Number("link_radius_m", &fp.link_radius_m, 0, 1));
  fp.has_ground = fault.Has("ground_z");
  VGM_RETURN_IF_ERROR(fault.Number("ground_z", &fp.ground_z_Rover, -100, 100));
  const json& boxes = fault.Child("keep_out");
  if (!boxes.is_null() && !boxes.is_array()) {
    return InvalidInput(fault.Name("keep_out") + ": expected a list of boxes");
  }
  for (size_t i = 0; i < (boxes.is_array() ? boxes.size() : 0); ++i) {
    KeepOutBox box;
    Fields b(boxes[i], fault.Name("keep_out") + "[" + std::to_string(i) + "]");
    VGM_RETURN_IF_ERROR(b.String("name", &box.name));
    VGM_RETURN_IF_ERROR(b.Vector3("min", &box.min_Rover));
    VGM_RETURN_IF_ERROR(b.Vector3("max", &box.max_Rover));
    VGM_RETURN_IF_ERROR(b.Check());
    if (!(box.min_Rover.array() < box.max_Rover.array()).all()) {
      return InvalidInput(b.Name("min") + ": must be below max on every axis");
    }
    if (box.name.empty()) box.name = "box " + std::to_string(i);
    fp.keep_out.push_back(box);
  }
  VGM_RETURN_IF_ERROR(fault.Check());

  Fields motion(top.Child("motion"), top.Name("motion"));
  VGM_RETURN_IF_ERROR(motion.Number("poll_ms", &c->motion.poll_ms, 1, 10000));
  VGM_RETURN_IF_ERROR(motion.Number("stall_ms", &c->motion.stall_ms, 10, 600000));
  VGM_RETURN_IF_ERROR(motion.Number("settle_ms", &c->motion.settle_ms, 0, 60000));
  VGM_RETURN_IF_ERROR(motion.Number("move_timeout_ms", &c->motion.move_timeout_ms, 1, 3600000));
  VGM_RETURN_IF_ERROR(motion.Number("idle_poll_ms", &c->motion.idle_poll_ms, 10, 600000));
  VGM_RETURN_IF_ERROR(
      motion.Number("approach_overshoot_rad", &c->motion.approach_overshoot_rad, 1e-4, 0.2));
  VGM_RETURN_IF_ERROR(motion.Check());
  if (c->motion.stall_ms <= c->motion.poll_ms) {
    return InvalidInput(motion.Name("stall_ms") + ": " + std::to_string(c->motion.stall_ms) +
                        " must exceed poll_ms (" + std::to_string(c->motion.poll_ms) + ")");
  }

  Fields plans(top.Child("plans"), top.Name("plans"));
  VGM_RETURN_IF_ERROR(plans.Number("max_sols_ahead", &c->plans.max_sols_ahead, 0, 10000));
  VGM_RETURN_IF_ERROR(plans.Number("max_poses", &c->plans.max_poses, 1, 100000));
  VGM_RETURN_IF_ERROR(
      plans.Number("max_image_bytes", &c->plans.max_image_bytes, 0, int64_t{1} << 40));
  VGM_RETURN_IF_ERROR(plans.Check());
  return top.Check();
}

}  // namespace

StatusOr<RoverConfig> ReadRoverConfig(const std::string& path) {
  VGM_ASSIGN_OR_RETURN(const json root, ReadJsonFile(path));
  RoverConfig config;
  VGM_RETURN_IF_ERROR(ReadConfig(root, path, &config));
  ResolveRelativeTo(path, {&config.database, &config.arm_model, &config.ground_public_key,
                           &config.tls.cert, &config.tls.key, &config.tls.ca,
                           &config.camera.tls.cert, &config.camera.tls.key, &config.camera.tls.ca});
  return config;
}

}  // namespace vgm
