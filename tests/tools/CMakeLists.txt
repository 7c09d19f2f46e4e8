include(GoogleTest)
add_executable(vgm_cli_tests vgm_cli_test.cc)
target_link_libraries(vgm_cli_tests PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(vgm_cli_tests PRIVATE VGM_BINARY="$<TARGET_FILE:vgm>"
                           VGM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(vgm_cli_tests vgm)
gtest_discover_tests(vgm_cli_tests PROPERTIES LABELS tools TIMEOUT 400 DISCOVERY_TIMEOUT 60)
