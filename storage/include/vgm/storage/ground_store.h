// The ground's database (ground.db): everything downlinked (images with their checksums, joint
// readings, plan outcomes), what the ground made of it (detections, samples, correction
// vectors, fitted models with their fit reports), what people did (targets, proposals with
// predicted residuals, approvals and rejections with who and why, signed plans) and an
// append-only audit log. Each downlink batch commits with its cursor in one transaction, so a
// server killed at any instant restarts where the last commit left off with nothing lost and
// nothing twice; every write is one BEGIN IMMEDIATE transaction of prepared statements.
//
// GroundStore owns the file and its one connection and hands out a repository per kind of
// record (ground_repositories.h); main.cc gives each part of the server the ones it uses.
#pragma once

#include <memory>
#include <string>

#include "vgm/common/status.h"
#include "vgm/storage/ground_records.h"
#include "vgm/storage/ground_repositories.h"

namespace vgm {

struct GroundDatabase;

class GroundStore {
 public:
  // Opens (creating and migrating to the current schema) the database at path; kInvalidInput
  // naming the file when it cannot be opened, fails PRAGMA quick_check, has a schema newer than
  // this build knows, or a schema other than its version's (a table missing or altered).
  static StatusOr<std::unique_ptr<GroundStore>> Open(const std::string& path);
  static int SchemaVersion();
  ~GroundStore();
  GroundStore(const GroundStore&) = delete;
  GroundStore& operator=(const GroundStore&) = delete;

  DownlinkRepository& downlink() { return *downlink_; }
  ObservationRepository& observations() { return *observations_; }
  ModelRepository& models() { return *models_; }
  TargetRepository& targets() { return *targets_; }
  PlanRepository& plans() { return *plans_; }
  AuditRepository& audit() { return *audit_; }

  // Copies the database, while it is in use, to a new file at `path` (a consistent snapshot,
  // checked with PRAGMA integrity_check); the pages copied. kInvalidInput when `path` exists.
  StatusOr<int> Backup(const std::string& path);

  // A small committed write (the meta row health_probe_unix_ms): whether the database still
  // takes writes, for the server's health.
  Status ProbeWritable();

 private:
  explicit GroundStore(std::unique_ptr<GroundDatabase> database);

  std::unique_ptr<GroundDatabase> database_;
  std::unique_ptr<DownlinkRepository> downlink_;
  std::unique_ptr<ObservationRepository> observations_;
  std::unique_ptr<ModelRepository> models_;
  std::unique_ptr<TargetRepository> targets_;
  std::unique_ptr<PlanRepository> plans_;
  std::unique_ptr<AuditRepository> audit_;
};

}  // namespace vgm
