#include "vgm/server/config.h"

#include <filesystem>
#include <fstream>
#include <set>

#include "vgm/algorithms/algorithm.h"
#include "vgm/common/display_text.h"
#include "vgm/io/json_fields.h"
#include "vgm/rpc/downlink_limits.h"

namespace vgm {

std::string ToString(Role role) {
  switch (role) {
    case Role::kViewer:
      return "viewer";
    case Role::kScience:
      return "science";
    case Role::kPlanner:
      return "planner";
  }
  return "unknown";
}

namespace {

using nlohmann::json;

constexpr double kIntMax = 2147483647.0;

Status ReadUsers(const json& users, const std::string& where, GroundConfig* c) {
  if (!users.is_array() || users.empty()) {
    return InvalidInput(where +
                        ": expected a non-empty array of {name, role, token_sha256 and/or "
                        "certificate}");
  }
  std::set<std::string> names, hashes, certificates;
  for (size_t i = 0; i < users.size(); ++i) {
    const std::string at = where + "[" + std::to_string(i) + "]";
    JsonFields f(users[i], at);
    GroundUser user;
    std::string role;
    VGM_RETURN_IF_ERROR(f.String("name", &user.name));
    VGM_RETURN_IF_ERROR(f.String("role", &role));
    VGM_RETURN_IF_ERROR(f.String("token_sha256", &user.token_sha256));
    VGM_RETURN_IF_ERROR(f.String("certificate", &user.certificate));
    VGM_RETURN_IF_ERROR(f.Check());
    if (user.name.empty()) return InvalidInput(f.Name("name") + ": required");
    if (role == "science") {
      user.role = Role::kScience;
    } else if (role == "planner") {
      user.role = Role::kPlanner;
    } else if (role == "viewer") {
      user.role = Role::kViewer;
    } else {
      return InvalidInput(f.Name("role") + ": '" + role + "' is not science, planner or viewer");
    }
    if (user.token_sha256.empty() && user.certificate.empty()) {
      return InvalidInput(at + ": needs token_sha256 or certificate (how the user authenticates)");
    }
    if (!user.token_sha256.empty() &&
        (user.token_sha256.size() != 64 ||
         user.token_sha256.find_first_not_of("0123456789abcdef") != std::string::npos)) {
      return InvalidInput(f.Name("token_sha256") + ": expected 64 lowercase hex digits");
    }
    if (!user.certificate.empty()) {
      VGM_RETURN_IF_ERROR(CheckName(f.Name("certificate"), user.certificate, 64));
    }
    if (!names.insert(user.name).second) return InvalidInput(f.Name("name") + ": duplicate");
    if (!user.token_sha256.empty() && !hashes.insert(user.token_sha256).second) {
      return InvalidInput(f.Name("token_sha256") + ": two users share a token");
    }
    if (!user.certificate.empty() && !certificates.insert(user.certificate).second) {
      return InvalidInput(f.Name("certificate") + ": two users share a certificate name");
    }
    c->users.push_back(user);
  }
  return Status::Ok();
}

Status ReadConfig(const json& root, const std::string& file, GroundConfig* c) {
  JsonFields top(root, file + ": config");
  VGM_RETURN_IF_ERROR(top.String("listen", &c->listen));
  VGM_RETURN_IF_ERROR(top.String("database", &c->database));
  VGM_RETURN_IF_ERROR(top.String("nominal", &c->nominal));
  VGM_RETURN_IF_ERROR(top.String("rover", &c->rover));
  VGM_RETURN_IF_ERROR(top.String("secret_key", &c->secret_key));
  VGM_RETURN_IF_ERROR(top.String("public_key", &c->public_key));
  VGM_RETURN_IF_ERROR(top.Number("rpc_timeout_ms", &c->rpc_timeout_ms, 100, 600000));
  VGM_RETURN_IF_ERROR(top.Number("heavy_work_slots", &c->heavy_work_slots, 0, 1024));
  VGM_RETURN_IF_ERROR(
      top.Number("calls_per_minute_per_user", &c->calls_per_minute_per_user, 1, 1000000));
  VGM_RETURN_IF_ERROR(top.Number("plan_lifetime_s", &c->plan_lifetime_s, 1, 1e9));
  VGM_RETURN_IF_ERROR(top.Number("approval_window_sols", &c->approval_window_sols, 0, 1000));
  VGM_RETURN_IF_ERROR(top.String("rover_id", &c->rover_id));
  VGM_RETURN_IF_ERROR(CheckName(top.Name("rover_id"), c->rover_id, 64));
  VGM_RETURN_IF_ERROR(ReadTlsOptions(top, "tls", true, &c->tls));
  VGM_RETURN_IF_ERROR(ReadTlsOptions(top, "rover_tls", false, &c->rover_tls));
  if (c->nominal.empty()) return InvalidInput(top.Name("nominal") + ": required");
  if (c->rover.empty()) return InvalidInput(top.Name("rover") + ": required");
  VGM_RETURN_IF_ERROR(ReadUsers(top.Child("users"), top.Name("users"), c));

  if (top.Has("algorithms")) {
    const json& list = top.Child("algorithms");
    if (!list.is_array() || list.empty()) {
      return InvalidInput(top.Name("algorithms") + ": expected a non-empty array of names");
    }
    c->algorithms.clear();
    for (const json& name : list) {
      if (!name.is_string() || !MakeAlgorithm(name.get<std::string>()).ok()) {
        return InvalidInput(top.Name("algorithms") + ": " + name.dump() +
                            " is not an algorithm (flight, hips, epec, dhtune, epec-interp, "
                            "joint, auto)");
      }
      c->algorithms.push_back(name.get<std::string>());
    }
  }
  (void)top.Child("algorithms");

  JsonFields calibration(top.Child("calibration"), top.Name("calibration"));
  VGM_RETURN_IF_ERROR(calibration.String("grid", &c->calibration.grid));
  VGM_RETURN_IF_ERROR(calibration.Check());
  if (c->calibration.grid.empty()) {
    return InvalidInput(calibration.Name("grid") + ": required (the calibration sweep's points)");
  }

  JsonFields detector(top.Child("detector"), top.Name("detector"));
  VGM_RETURN_IF_ERROR(detector.Number("radius_px", &c->detector.radius_px, 2, 1e4));
  VGM_RETURN_IF_ERROR(detector.Number("sigma_px", &c->detector.sigma_px, 1e-3, 10));
  VGM_RETURN_IF_ERROR(detector.Check());

  JsonFields match(top.Child("stereo_match"), top.Name("stereo_match"));
  VGM_RETURN_IF_ERROR(match.Number("range_min_m", &c->stereo_match.range_min_m, 1e-3, 1e4));
  VGM_RETURN_IF_ERROR(match.Number("range_max_m", &c->stereo_match.range_max_m, 1e-3, 1e4));
  VGM_RETURN_IF_ERROR(match.Number("half_window_px", &c->stereo_match.half_window_px, 1, 64));
  VGM_RETURN_IF_ERROR(match.Number("min_score", &c->stereo_match.min_score, -1, 1));
  VGM_RETURN_IF_ERROR(match.Number("min_margin", &c->stereo_match.min_margin, 0, 2));
  VGM_RETURN_IF_ERROR(
      match.Number("max_reprojection_px", &c->stereo_match.max_reprojection_px, 0.01, 1e4));
  VGM_RETURN_IF_ERROR(match.Check());
  if (!(c->stereo_match.range_max_m > c->stereo_match.range_min_m)) {
    return InvalidInput(match.Name("range_max_m") + ": must exceed range_min_m");
  }

  JsonFields downlink(top.Child("downlink"), top.Name("downlink"));
  VGM_RETURN_IF_ERROR(downlink.Number("poll_ms", &c->downlink.poll_ms, 10, 3600000));
  VGM_RETURN_IF_ERROR(downlink.Number("chunk_bytes", &c->downlink.chunk_bytes, rpc::kMinChunkBytes,
                                      rpc::kMaxChunkBytes));
  VGM_RETURN_IF_ERROR(downlink.Number("timeout_ms", &c->downlink.timeout_ms, 100, kIntMax));
  VGM_RETURN_IF_ERROR(downlink.Check());
  return top.Check();
}

}  // namespace

StatusOr<GroundConfig> ReadGroundConfig(const std::string& path) {
  VGM_ASSIGN_OR_RETURN(const json root, ReadJsonFile(path));
  GroundConfig config;
  VGM_RETURN_IF_ERROR(ReadConfig(root, path, &config));
  ResolveRelativeTo(path,
                    {&config.database, &config.nominal, &config.secret_key, &config.public_key,
                     &config.calibration.grid, &config.tls.cert, &config.tls.key, &config.tls.ca,
                     &config.rover_tls.cert, &config.rover_tls.key, &config.rover_tls.ca});
  return config;
}

}  // namespace vgm
