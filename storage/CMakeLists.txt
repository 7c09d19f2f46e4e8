# vgm_storage: the SQLite databases (schemas, migrations, repositories); SQLite stays in src/.
add_library(vgm_storage
  src/rover_store.cc
  src/ground_store.cc
  src/ground_rows.cc
  src/audit_repository.cc
  src/downlink_repository.cc
  src/model_repository.cc
  src/observation_repository.cc
  src/plan_repository.cc
  src/target_repository.cc
)
add_library(vgm::storage ALIAS vgm_storage)
target_include_directories(vgm_storage PUBLIC include PRIVATE src)
target_link_libraries(vgm_storage PUBLIC vgm::geometry PRIVATE PkgConfig::SQLITE3 nlohmann_json::nlohmann_json)
vgm_add_warnings(vgm_storage)
