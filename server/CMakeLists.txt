# vgm_server: the ground server's parts (rover link, downlink intake, observation, model bank,
# targeting, planning, views, access, the sync cycle) and its gRPC adapter; vgm-groundd wires
# them together.
add_library(vgm_server
  src/access.cc
  src/config.cc
  src/downlink_intake.cc
  src/ground.cc
  src/ground_service.cc
  src/heavy_work.cc
  src/model_bank.cc
  src/observer.cc
  src/planner.cc
  src/rover_link.cc
  src/targeting.cc
  src/views.cc
)
add_library(vgm::server ALIAS vgm_server)
target_include_directories(vgm_server PUBLIC include PRIVATE src)
target_link_libraries(vgm_server PUBLIC vgm::algorithms vgm::imaging vgm::storage vgm::plan vgm::proto
                      vgm::rpc
                      PRIVATE nlohmann_json::nlohmann_json)
vgm_add_warnings(vgm_server)

add_executable(vgm-groundd src/main.cc)
target_include_directories(vgm-groundd PRIVATE src)
target_link_libraries(vgm-groundd PRIVATE vgm::server CLI11::CLI11)
vgm_add_warnings(vgm-groundd)
