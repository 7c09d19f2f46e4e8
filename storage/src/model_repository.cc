#include <nlohmann/json.hpp>

#include "ground_repositories_sqlite.h"

namespace vgm {
namespace {

using ground_rows::kModelColumns;
using ground_rows::ReadModel;

class SqliteModelRepository final : public ModelRepository, GroundTables {
 public:
  explicit SqliteModelRepository(GroundDatabase* database) : GroundTables(database) {}

  StatusOr<int64_t> InsertModel(const StoredModel& m, const std::string& user) override {
    std::lock_guard lock(mutex_);
    int64_t id = 0;
    const Status committed = db_.Transaction([&]() -> Status {
      VGM_ASSIGN_OR_RETURN(
          auto s, db_.Prepare("INSERT INTO models (algorithm, sample_count, last_sample_id, files, "
                              "report, residual_before, residual_after, residual_unit, "
                              "created_unix_ms) VALUES (?,?,?,?,?,?,?,?,?)"));
      nlohmann::json files = nlohmann::json::object();
      for (const auto& [name, content] : m.files) files[name] = content;
      s.Bind(1, m.algorithm);
      s.Bind(2, int64_t{m.sample_count});
      s.Bind(3, m.last_sample_id);
      s.Bind(4, files.dump());
      s.Bind(5, m.report_json);
      s.BindDouble(6, m.residual_before);
      s.BindDouble(7, m.residual_after);
      s.Bind(8, m.residual_unit);
      s.Bind(9, m.created_unix_ms != 0 ? m.created_unix_ms : UnixMs());
      VGM_RETURN_IF_ERROR(s.Run());
      id = LastId();
      char detail[160];
      std::snprintf(detail, sizeof(detail), "%s model %lld on %d samples, %.3f -> %.3f %s",
                    m.algorithm.c_str(), static_cast<long long>(id), m.sample_count,
                    m.residual_before, m.residual_after, m.residual_unit.c_str());
      return AuditLocked(user, "fit", detail);
    });
    if (!committed.ok()) return committed;
    return id;
  }

  StatusOr<std::map<std::string, StoredModel>> CurrentModels() override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare(std::string("SELECT ") + kModelColumns +
                                             " FROM models WHERE id IN (SELECT MAX(id) FROM "
                                             "models GROUP BY algorithm)"));
    std::map<std::string, StoredModel> models;
    while (true) {
      VGM_ASSIGN_OR_RETURN(bool row, s.Step());
      if (!row) break;
      VGM_ASSIGN_OR_RETURN(StoredModel m, ReadModel(s));
      models[m.algorithm] = std::move(m);
    }
    return models;
  }
};

}  // namespace

std::unique_ptr<ModelRepository> MakeSqliteModelRepository(GroundDatabase* database) {
  return std::make_unique<SqliteModelRepository>(database);
}

}  // namespace vgm
