include(GoogleTest)
add_executable(core_tests
  projection_test.cc
  elementary_test.cc
  model_io_test.cc
  triangulate_test.cc
  predicted_fiducial_test.cc
  epipolar_match_test.cc
  csv_test.cc
  display_text_test.cc
  dh_chain_test.cc
  linearize_test.cc
  simulated_truth_test.cc
  stereo_outliers_test.cc
  algorithms_test.cc
  baseline_test.cc
  fiducial_test.cc
  render_test.cc
  blurred_saddle_test.cc
  detect_test.cc
  image_test.cc
)
target_link_libraries(core_tests PRIVATE vgm::core GTest::gtest_main nlohmann_json::nlohmann_json
                      Ceres::ceres ${OpenCV_LIBS})
target_compile_definitions(core_tests PRIVATE VGM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The algorithms' private cost header: its Jacobian is tested against central differences.
target_include_directories(core_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                                              ${PROJECT_SOURCE_DIR}/core/algorithms/src)
gtest_discover_tests(core_tests PROPERTIES LABELS core DISCOVERY_TIMEOUT 60)

# The mrcal cross-check: a fixture writes mrcal's reference values, then the C++ test compares.
find_program(VGM_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
add_test(NAME mrcal_reference
  COMMAND ${VGM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/mrcal_reference.py
          $<TARGET_FILE:vgm> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/mrcal_reference.json)
set_tests_properties(mrcal_reference PROPERTIES FIXTURES_SETUP mrcal LABELS core TIMEOUT 120)
add_executable(mrcal_crosscheck_tests mrcal_crosscheck_test.cc)
target_link_libraries(mrcal_crosscheck_tests PRIVATE vgm::core GTest::gtest_main
                      nlohmann_json::nlohmann_json)
target_compile_definitions(mrcal_crosscheck_tests PRIVATE VGM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(mrcal_crosscheck_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
gtest_discover_tests(mrcal_crosscheck_tests
  PROPERTIES LABELS core FIXTURES_REQUIRED mrcal
             ENVIRONMENT VGM_MRCAL_REFERENCE=${CMAKE_CURRENT_BINARY_DIR}/mrcal_reference.json
  DISCOVERY_TIMEOUT 60)
