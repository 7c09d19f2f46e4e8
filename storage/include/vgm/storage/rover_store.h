// The rover's own database (rover.db): the plan queue and the downlink outbox. Every state
// change of a plan and the records it produces commit in one transaction, so a daemon killed at
// any instant restarts with each plan exactly once pending, executing, executed, rejected or
// aborted, and the outbox holding exactly the records of what completed.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vgm/common/plan_state.h"
#include "vgm/common/status.h"

namespace vgm {

struct StoredPlan {
  uint64_t sequence = 0;
  int64_t sol = 0;
  std::string plan_id;
  PlanState state = PlanState::kPending;
  std::string reason;
  int poses_done = 0;
  int poses_total = 0;
  int64_t received_unix_ms = 0;
  int64_t started_unix_ms = 0;
  int64_t finished_unix_ms = 0;
  std::string signed_plan;  // the uplinked bytes, as received
};

// One downlink record; payload is opaque to the store (the daemon's serialized messages, PNGs).
struct OutboxRecord {
  uint64_t cursor = 0;  // assigned by the store, strictly increasing
  std::string kind;     // "outcome", "reading", "image"
  uint64_t plan_sequence = 0;
  int pose_index = -1;
  std::string camera;  // images: "left" or "right"
  std::string payload;
};

class RoverStore {
 public:
  // Opens (creating and migrating) the database at path; kInvalidInput naming the file when it
  // cannot be opened or is not a rover database of a known version.
  static StatusOr<std::unique_ptr<RoverStore>> Open(const std::string& path);
  virtual ~RoverStore() = default;

  // Adds a new plan (its sequence must be new) together with outbox records, atomically.
  virtual Status InsertPlan(const StoredPlan& plan, const std::vector<OutboxRecord>& records) = 0;
  // Rewrites a plan's state fields together with outbox records, atomically.
  virtual Status UpdatePlan(const StoredPlan& plan, const std::vector<OutboxRecord>& records) = 0;
  virtual Status Append(const std::vector<OutboxRecord>& records) = 0;

  virtual StatusOr<std::optional<StoredPlan>> FindPlan(uint64_t sequence) = 0;
  // Plans in sequence order, without their signed bytes (FindPlan has them); with a state, only
  // those in it.
  virtual StatusOr<std::vector<StoredPlan>> Plans(std::optional<PlanState> state) = 0;
  virtual StatusOr<uint64_t> HighestSequence() = 0;

  virtual StatusOr<std::vector<OutboxRecord>> OutboxAfter(uint64_t cursor, uint32_t limit) = 0;
  virtual StatusOr<uint64_t> LastCursor() = 0;

  // A small committed write (the meta row health_probe_unix_ms): whether the database still
  // takes writes, for the daemon's health.
  virtual Status ProbeWritable() = 0;

  // Small persistent integers (the manual sol, the clock's epoch, the command sequence).
  virtual StatusOr<std::optional<int64_t>> GetValue(const std::string& key) = 0;
  virtual Status SetValue(const std::string& key, int64_t value) = 0;
};

}  // namespace vgm
