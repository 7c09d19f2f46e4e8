include(GoogleTest)
# Unit tests of the server's components.
add_executable(server_tests access_test.cc config_test.cc downlink_intake_test.cc model_bank_test.cc
               planner_test.cc heavy_work_test.cc)
target_link_libraries(server_tests PRIVATE vgm::server GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(server_tests PRIVATE VGM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
vgm_add_warnings(server_tests)
gtest_discover_tests(server_tests PROPERTIES LABELS server DISCOVERY_TIMEOUT 60)

# Integration: the real vgm-groundd against the real rover side, or a scripted rover.
add_executable(ground_tests ground_e2e_test.cc ground_offnominal_test.cc ground_tls_test.cc
               sol_soak_test.cc)
target_link_libraries(ground_tests PRIVATE vgm::plan vgm::proto vgm::rpc vgm::core
                      GTest::gtest_main nlohmann_json::nlohmann_json PkgConfig::SQLITE3)
target_include_directories(ground_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(ground_tests PRIVATE VGM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           VGM_TESTBED_BINARY="$<TARGET_FILE:vgm-testbed>"
                           VGM_ROVERD_BINARY="$<TARGET_FILE:vgm-roverd>"
                           VGM_GROUNDD_BINARY="$<TARGET_FILE:vgm-groundd>"
                           VGMCTL_BINARY="$<TARGET_FILE:vgmctl>")
add_dependencies(ground_tests vgm-testbed vgm-roverd vgm-groundd vgmctl)
vgm_add_warnings(ground_tests)
gtest_discover_tests(ground_tests PROPERTIES LABELS ground TIMEOUT 600 DISCOVERY_TIMEOUT 60)
