// The SQLite repositories of ground.db, one file each (storage/src/*_repository.cc).
#pragma once

#include <memory>

#include "ground_tables.h"
#include "vgm/storage/ground_repositories.h"

namespace vgm {

std::unique_ptr<DownlinkRepository> MakeSqliteDownlinkRepository(GroundDatabase* database);
std::unique_ptr<ObservationRepository> MakeSqliteObservationRepository(GroundDatabase* database);
std::unique_ptr<ModelRepository> MakeSqliteModelRepository(GroundDatabase* database);
std::unique_ptr<TargetRepository> MakeSqliteTargetRepository(GroundDatabase* database);
std::unique_ptr<PlanRepository> MakeSqlitePlanRepository(GroundDatabase* database);
std::unique_ptr<AuditRepository> MakeSqliteAuditRepository(GroundDatabase* database);

}  // namespace vgm
