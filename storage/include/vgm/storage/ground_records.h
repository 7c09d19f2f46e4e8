// The records of the ground's database (ground.db), as its repositories read and write them.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "vgm/common/plan_state.h"
#include "vgm/common/status.h"
#include "vgm/io/dataset.h"
#include "vgm/stereo/correction_vector.h"
#include "vgm/stereo/predicted_fiducial.h"

namespace vgm {

struct GroundImage {
  int64_t id = 0;  // assigned by the store
  uint64_t plan_sequence = 0;
  int pose_index = 0;
  std::string camera;  // "left" or "right"
  uint64_t cursor = 0;
  std::string sha256;  // as the rover stated it
  std::string png;
  bool ok = true;  // false: kept, but refused (checksum, size or decoding); reason says why
  std::string reason;
  int64_t received_unix_ms = 0;
};

struct GroundReading {
  uint64_t plan_sequence = 0;
  int pose_index = 0;
  Eigen::VectorXd q_commanded, q_measured;
  int64_t unix_ms = 0;
  Eigen::VectorXd approach;  // per joint -1, 0 (not known) or 1; empty: not reported
};

struct GroundOutcome {
  uint64_t cursor = 0;
  uint64_t plan_sequence = 0;
  PlanState state = PlanState::kPending;  // the rover's five
  std::string reason;
  int poses_done = 0;
  int poses_total = 0;
  int64_t unix_ms = 0;
};

// What one pull brought, up to and including `cursor`.
struct DownlinkBatch {
  uint64_t cursor = 0;
  std::vector<GroundImage> images;
  std::vector<GroundReading> readings;
  std::vector<GroundOutcome> outcomes;
};

struct DetectionRecord {
  int64_t image_id = 0;
  bool found = false;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  double confidence = 0;
  std::string reason;  // why not found
};

// An image's record without its bytes, with its plan and its detection: what a list shows.
struct GroundImageInfo {
  int64_t id = 0;
  uint64_t plan_sequence = 0;
  int pose_index = 0;
  std::string camera;
  bool ok = true;
  std::string reason;
  int64_t bytes = 0;
  std::string png_head;  // the PNG's first 33 bytes (signature and IHDR: size and depth)
  int64_t received_unix_ms = 0;
  int64_t sol = -1;       // of its plan (-1: a plan the ground did not make)
  std::string plan_kind;  // calibration, move, or empty
  int64_t target_id = 0;
  std::optional<DetectionRecord> detection;
};

// A downlinked pose whose two images have not been through the detector yet.
struct PoseToObserve {
  uint64_t plan_sequence = 0;
  int pose_index = 0;
  int64_t target_id = 0;  // of the plan; 0 for calibration
  std::string plan_kind;  // calibration, move, or empty for a plan the ground did not make
  GroundReading reading;
  GroundImage left, right;
};

struct StoredSample {
  int64_t id = 0;
  uint64_t plan_sequence = 0;
  int pose_index = 0;
  int64_t target_id = 0;  // 0: calibration (trains the models); else that target's online pose
  Sample sample;
};

// The samples themselves, in order, for a fit or an online proposal.
std::vector<Sample> SamplesOf(const std::vector<StoredSample>& stored);

// The workspace correction vector of a sample (EPEC's raw data): P_kin - P_vis at P_vis.
struct Observation {
  uint64_t plan_sequence = 0;
  int pose_index = 0;
  DetectionRecord left, right;
  std::optional<StoredSample> sample;          // when both were found
  std::optional<CorrectionVector> correction;  // stored without its covariance (from the sample)
};

struct StoredModel {
  int64_t id = 0;
  std::string algorithm;
  int sample_count = 0;
  int64_t last_sample_id = 0;                // trained on the calibration samples with id <= this
  std::map<std::string, std::string> files;  // the standard files (docs/interfaces.md §5)
  std::string report_json;                   // fit.json
  double residual_before = 0, residual_after = 0;
  std::string residual_unit;
  int64_t created_unix_ms = 0;
};

struct GroundTarget {
  int64_t id = 0;
  std::string name;
  Eigen::Vector2d uv_left = Eigen::Vector2d::Zero(), uv_right = Eigen::Vector2d::Zero();
  double correlation_score = 0;  // 0 when both pixels were designated
  std::string designated_by;
  uint64_t image_plan = 0;
  int image_pose = 0;
  Eigen::Vector3d p_Rover = Eigen::Vector3d::Zero();  // flight triangulation
  int64_t created_unix_ms = 0;
};

struct StoredProposal {
  int64_t id = 0;
  int64_t target_id = 0;
  std::string algorithm;
  int64_t model_id = 0;
  int online_samples = 0;
  Eigen::VectorXd q;  // empty when there is no joint command (note says why)
  double predicted_residual_mm = 0;
  std::string status = "open";  // open, approved, rejected
  std::string note;
  int64_t created_unix_ms = 0;
  std::optional<PredictedFiducial> predicted;  // absent without a joint command
  // The side each joint is to be driven into q from (+1 up, -1 down, 0 either), which the
  // approved move asks the rover for; empty when the command assumes none.
  Eigen::VectorXd approach;
};

struct StoredDecision {
  int64_t proposal_id = 0;
  std::string user;
  bool approve = false;
  std::string reason;
  int64_t unix_ms = 0;
};

struct GroundPlan {
  uint64_t sequence = 0;
  int64_t sol = 0;
  std::string plan_id;
  std::string kind;  // calibration, move
  int64_t proposal_id = 0;
  int64_t target_id = 0;
  std::string approved_by;
  std::string reason;
  std::string signed_plan;               // the bytes uplinked
  PlanState state = PlanState::kSigned;  // signed, then uplinked or the rover's states
  std::string rover_reason;
  int poses = 0;
  int64_t created_unix_ms = 0;
};

// How far a plan has come, from the downlink: poses the rover reports done (of its total), poses
// with both images on the ground, poses done with (both images through the detector or
// refused), and the ones with the fiducial found in both (samples).
struct PlanProgress {
  int poses_done = 0;
  int poses_total = 0;
  int poses_downlinked = 0;
  int poses_observed = 0;
  int poses_detected = 0;
};

// A page of a list, by its key (an id, or a plan's sequence): the first `limit` rows whose key
// is after `after`, or, with `newest`, the last `limit` rows (`after` ignored); by key either way.
struct PageRequest {
  int64_t after = 0;
  int limit = 0;
  bool newest = false;
};

struct AuditRecord {
  int64_t id = 0;
  int64_t unix_ms = 0;
  std::string user;
  std::string action;
  std::string detail;
};

struct GroundCounts {
  int images = 0, images_refused = 0, samples = 0, detections_refused = 0;
};

// What an approval is decided on, read inside the approval's transaction so that nothing can
// change between the decision and its record.
struct ApprovalFacts {
  int64_t proposal_id = 0;                 // as asked; 0 for a calibration sweep
  std::optional<StoredProposal> proposal;  // that proposal, if it exists
  int64_t current_model_id = 0;            // the newest model of its algorithm (0: none)
  int observed_poses = 0;                  // its target's observed poses now
  std::optional<GroundPlan> sol_holder;    // a live (not rejected) plan already in the sol
  uint64_t highest_sequence = 0;           // of every stored plan
};
// The caller's rules turn the facts into the plan to store, signed, or a refusal.
using ApprovalDecision = std::function<StatusOr<GroundPlan>(const ApprovalFacts&)>;

}  // namespace vgm
