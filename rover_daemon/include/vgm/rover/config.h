// vgm-roverd's configuration (a JSON file; docs/rover.md lists every field). Relative paths are
// relative to the configuration file's folder.
#pragma once

#include <cstdint>
#include <string>

#include "vgm/common/status.h"
#include "vgm/hw/modbus_arm_controller.h"
#include "vgm/rover/fault_protection.h"
#include "vgm/rpc/downlink_limits.h"
#include "vgm/rpc/tls.h"

namespace vgm {

struct CameraConfig {
  std::string kind = "testbed";  // "testbed" or "video_capture"
  std::string address;           // testbed: host:port of TestbedService
  int timeout_ms = 10000;
  std::string left, right;      // video_capture: device, URL or image sequence
  std::string backend = "any";  // video_capture: any, v4l2, ffmpeg, gstreamer, images
  std::string module;           // video_capture: the module's path; empty: the one built with vgm
  TlsOptions tls;               // testbed: its CA, this rover's client certificate
};

struct SolConfig {
  int64_t length_ms = 88'775'000;
  bool manual = false;
  int64_t first_sol = 0;
  // The instant sol first_sol began; 0: the daemon's first start (kept in its database).
  int64_t epoch_unix_ms = 0;
};

struct MotionConfig {
  int poll_ms = 20;              // controller status poll while moving
  int stall_ms = 1000;  // a gap longer than this between polls while moving aborts the plan
  int settle_ms = 100;           // after arrival, before the reading and the images
  int move_timeout_ms = 120000;  // a move not arrived by then is stopped and the plan aborted
  int idle_poll_ms = 1000;       // status (and link) check while idle
  // How far past its target a joint goes to end a move from the side the plan asks for: beyond
  // any gear train's lost motion (a planetary arm's is well under half a degree).
  double approach_overshoot_rad = 0.02;
};

// What one plan may ask for; beyond it the uplink is refused (docs/rover.md).
struct PlanLimits {
  int64_t max_sols_ahead = 10;  // a plan's sol at most this many past the rover's
  int max_poses = 500;          // poses per sweep
  // Images a plan may write to rover.db; the plan is aborted before the capture that would
  // pass it (their size is known only when taken).
  int64_t max_image_bytes = int64_t{1} << 30;
};

struct RoverConfig {
  // This rover's identity: it runs only plans signed for it (PlanBody.rover_id).
  std::string rover_id = "vgm-rover";
  std::string listen = "127.0.0.1:0";
  TlsOptions tls;  // this daemon's server (its one client: the ground)
  std::string database = "rover.db";
  std::string arm_model;
  std::string ground_public_key;
  ModbusOptions modbus;
  CameraConfig camera;
  SolConfig sol;
  FaultProtectionOptions fault_protection;
  MotionConfig motion;
  PlanLimits plans;
  uint32_t downlink_chunk_bytes = rpc::kDefaultChunkBytes;
};

// Strict: an unknown field, a wrong type or a value out of range is an error naming the file
// and the field.
StatusOr<RoverConfig> ReadRoverConfig(const std::string& path);

}  // namespace vgm
