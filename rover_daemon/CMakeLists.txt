# vgm_rover: the daemon's components (fault protection, sol clock, configuration, the executor
# and its gRPC adapter); vgm-roverd wires them to the hardware.
add_library(vgm_rover
  src/config.cc
  src/fault_protection.cc
  src/rover.cc
  src/rover_service.cc
  src/sol_clock.cc
)
add_library(vgm::rover ALIAS vgm_rover)
target_include_directories(vgm_rover PUBLIC include PRIVATE src)
target_link_libraries(vgm_rover PUBLIC vgm::geometry vgm::hw vgm::storage vgm::plan vgm::proto vgm::rpc
                      PRIVATE nlohmann_json::nlohmann_json)
vgm_add_warnings(vgm_rover)

add_executable(vgm-roverd src/main.cc)
target_include_directories(vgm-roverd PRIVATE src)
target_link_libraries(vgm-roverd PRIVATE vgm::rover CLI11::CLI11)
target_compile_definitions(vgm-roverd PRIVATE
                           VGM_VIDEO_CAPTURE_MODULE="$<TARGET_FILE:vgm_video_capture>")
add_dependencies(vgm-roverd vgm_video_capture)
vgm_add_warnings(vgm-roverd)
