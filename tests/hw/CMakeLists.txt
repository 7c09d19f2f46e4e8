include(GoogleTest)
add_executable(hw_tests modbus_test.cc video_capture_camera_test.cc)
target_link_libraries(hw_tests PRIVATE vgm::testbed vgm::hw vgm::core GTest::gtest_main)
target_compile_definitions(hw_tests PRIVATE VGM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           VGM_VIDEO_CAPTURE_MODULE="$<TARGET_FILE:vgm_video_capture>")
add_dependencies(hw_tests vgm_video_capture)
vgm_add_warnings(hw_tests)
gtest_discover_tests(hw_tests PROPERTIES LABELS hw TIMEOUT 60 DISCOVERY_TIMEOUT 60)
