find_package(benchmark REQUIRED)
add_executable(core_bench core_bench.cc)
target_link_libraries(core_bench PRIVATE vgm::core benchmark::benchmark)
target_compile_definitions(core_bench PRIVATE VGM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(core_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
vgm_add_warnings(core_bench)

add_executable(science_bench science_bench.cc)
target_link_libraries(science_bench PRIVATE vgm::core benchmark::benchmark)
target_compile_definitions(science_bench PRIVATE VGM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(science_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
vgm_add_warnings(science_bench)

add_executable(imaging_bench imaging_bench.cc)
target_link_libraries(imaging_bench PRIVATE vgm::core benchmark::benchmark)
target_compile_definitions(imaging_bench PRIVATE VGM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(imaging_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
vgm_add_warnings(imaging_bench)

# The rover daemon's footprint and speed on the real processes (not Google Benchmark: it
# measures whole processes over sols).
add_executable(rover_bench rover_bench.cc)
target_link_libraries(rover_bench PRIVATE vgm::rover vgm::plan vgm::proto vgm::core
                      nlohmann_json::nlohmann_json)
target_include_directories(rover_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(rover_bench PRIVATE VGM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           VGM_TESTBED_BINARY="$<TARGET_FILE:vgm-testbed>"
                           VGM_ROVERD_BINARY="$<TARGET_FILE:vgm-roverd>")
add_dependencies(rover_bench vgm-testbed vgm-roverd)
vgm_add_warnings(rover_bench)

add_executable(ground_bench ground_bench.cc)
target_link_libraries(ground_bench PRIVATE vgm::plan vgm::proto vgm::core nlohmann_json::nlohmann_json
                      PkgConfig::SQLITE3)
target_include_directories(ground_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(ground_bench PRIVATE VGM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           VGM_TESTBED_BINARY="$<TARGET_FILE:vgm-testbed>"
                           VGM_ROVERD_BINARY="$<TARGET_FILE:vgm-roverd>"
                           VGM_GROUNDD_BINARY="$<TARGET_FILE:vgm-groundd>")
add_dependencies(ground_bench vgm-testbed vgm-roverd vgm-groundd)
vgm_add_warnings(ground_bench)

add_executable(review_bench review_bench.cc)
target_link_libraries(review_bench PRIVATE vgm::review vgm::storage vgm::plan vgm::core
                      nlohmann_json::nlohmann_json benchmark::benchmark)
target_compile_definitions(review_bench PRIVATE VGM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           VGM_GROUNDD_BINARY="$<TARGET_FILE:vgm-groundd>")
target_include_directories(review_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/core
                           ${PROJECT_SOURCE_DIR}/tests)
add_dependencies(review_bench vgm-groundd)
vgm_add_warnings(review_bench)
