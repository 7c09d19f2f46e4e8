include(GoogleTest)
add_executable(core_tests
  projection_test.cc
  model_io_test.cc
  triangulate_test.cc
  csv_test.cc
  dh_chain_test.cc
)
target_link_libraries(core_tests PRIVATE vgm::core GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(core_tests PRIVATE VGM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(core_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
gtest_discover_tests(core_tests PROPERTIES LABELS core DISCOVERY_TIMEOUT 60)
