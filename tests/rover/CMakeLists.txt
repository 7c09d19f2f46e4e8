include(GoogleTest)
# Unit tests of the daemon's components.
add_executable(rover_tests fault_protection_test.cc sol_clock_test.cc config_test.cc rover_test.cc)
target_link_libraries(rover_tests PRIVATE vgm::rover vgm::testbed GTest::gtest_main
                      nlohmann_json::nlohmann_json)
target_compile_definitions(rover_tests PRIVATE VGM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
vgm_add_warnings(rover_tests)
gtest_discover_tests(rover_tests PROPERTIES LABELS rover DISCOVERY_TIMEOUT 60)

# Integration: the real vgm-testbed and vgm-roverd processes on loopback.
add_executable(rover_daemon_tests rover_daemon_test.cc)
target_link_libraries(rover_daemon_tests PRIVATE vgm::rover vgm::plan vgm::proto vgm::core
                      GTest::gtest_main nlohmann_json::nlohmann_json)
target_include_directories(rover_daemon_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(rover_daemon_tests PRIVATE VGM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           VGM_TESTBED_BINARY="$<TARGET_FILE:vgm-testbed>"
                           VGM_ROVERD_BINARY="$<TARGET_FILE:vgm-roverd>"
                           VGM_BINARY="$<TARGET_FILE:vgm>")
add_dependencies(rover_daemon_tests vgm-testbed vgm-roverd vgm)
vgm_add_warnings(rover_daemon_tests)
gtest_discover_tests(rover_daemon_tests PROPERTIES LABELS rover TIMEOUT 180 DISCOVERY_TIMEOUT 60)
