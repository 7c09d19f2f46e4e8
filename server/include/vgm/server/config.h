// vgm-groundd's configuration (one JSON file; docs/ground.md has every field). Relative paths
// are relative to the file. Unknown fields and out-of-range values are refused by name.
#pragma once

#include <string>
#include <vector>

#include "vgm/common/status.h"
#include "vgm/rpc/downlink_limits.h"
#include "vgm/rpc/tls.h"

namespace vgm {

enum class Role { kViewer, kScience, kPlanner };
std::string ToString(Role role);

struct GroundUser {
  std::string name;
  Role role = Role::kViewer;
  std::string token_sha256;  // hex SHA-256 of the user's bearer token (may be empty); not the token
  // The common name of the user's client certificate (mutual TLS; may be empty).
  std::string certificate;
};

struct GroundConfig {
  std::string listen = "127.0.0.1:0";
  std::string database = "ground.db";
  std::string nominal;  // directory with left.cahvore, right.cahvore, arm.json
  std::string rover;    // the rover daemon's gRPC address
  std::string secret_key = "ground.key";
  std::string public_key = "ground.pub";
  std::vector<GroundUser> users;
  std::vector<std::string> algorithms = {"flight", "hips", "epec", "dhtune", "joint"};
  struct Calibration {
    std::string grid;  // grid.json: the workspace points the calibration sweep visits
  } calibration;
  struct Detector {
    double radius_px = 40;  // around the kinematic prediction
    // The detector's stated 1-sigma accuracy: the fits' least residual scale and the
    // correction vectors' noise (vgm's detector: docs/imaging.md).
    double sigma_px = 0.1;
  } detector;
  struct StereoMatch {
    double range_min_m = 0.2;
    double range_max_m = 5.0;
    int half_window_px = 7;
    double min_score = 0.8;
    double min_margin = 0.1;
    // A designated pair whose triangulated point reprojects farther than this from either
    // pixel is refused: its rays miss each other, the pixels are not of one point. Well above
    // the vertical disparity a shifted calibration gives (a few px).
    double max_reprojection_px = 8.0;
  } stereo_match;
  struct Downlink {
    int poll_ms = 1000;  // how often the rover is asked for new records
    int chunk_bytes = static_cast<int>(rpc::kDefaultChunkBytes);
    int timeout_ms = 30000;
  } downlink;
  int rpc_timeout_ms = 10000;  // uplink and status calls to the rover
  // Expensive calls computing at once (proposals, matching, sync); 0: every core but one.
  int heavy_work_slots = 0;
  // Calls one user (one identity, whatever its address) may make per minute; more are refused
  // with RESOURCE_EXHAUSTED until the minute ends, so one identity cannot take the server.
  int calls_per_minute_per_user = 3000;
  int64_t plan_lifetime_s = 2 * 88775;  // a signed plan expires this long after approval
  // An approval is for the rover's current sol or one of the next this many (a plan for a later
  // sol would expire before it: keep plan_lifetime_s at least this many sols).
  int64_t approval_window_sols = 2;
  // The rover this ground plans for: every signed plan names it, and a rover with another
  // identity refuses the plan (the same key may sign for several rovers).
  std::string rover_id = "vgm-rover";
  TlsOptions tls;        // this server's (clients: vgmctl, vgm-review)
  TlsOptions rover_tls;  // the link to vgm-roverd: its CA, this ground's client certificate
};

// kInvalidInput naming the file and field.
StatusOr<GroundConfig> ReadGroundConfig(const std::string& path);

}  // namespace vgm
