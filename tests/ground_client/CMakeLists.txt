include(GoogleTest)
find_package(Qt6 REQUIRED COMPONENTS Test)

# The review client's drawing and data, without a server.
add_executable(review_tests render_test.cc review_data_test.cc qt_main.cc)
target_link_libraries(review_tests PRIVATE vgm::review GTest::gtest)
target_compile_definitions(review_tests PRIVATE VGM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
vgm_add_warnings(review_tests)
# Under the sanitizers, Qt's own process-lifetime allocations are not leaks of ours (lsan.supp);
# intercept_tls_get_addr=0 keeps LeakSanitizer's tracer from faulting on Qt's plugins' dynamic
# TLS at exit (deploy/test.sh says why), also when this ctest is run on its own.
set(VGM_QT_LSAN "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:intercept_tls_get_addr=0")
gtest_discover_tests(review_tests PROPERTIES LABELS client
                     ENVIRONMENT "QT_QPA_PLATFORM=offscreen;${VGM_QT_LSAN}" DISCOVERY_TIMEOUT 60)

# The real window, driven by QTest, against the real vgm-groundd, vgm-roverd and vgm-testbed.
add_executable(review_window_tests review_window_test.cc qt_main.cc)
target_link_libraries(review_window_tests PRIVATE vgm::review vgm::core Qt6::Test GTest::gtest
                      nlohmann_json::nlohmann_json)
target_include_directories(review_window_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(review_window_tests PRIVATE VGM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           VGM_TESTBED_BINARY="$<TARGET_FILE:vgm-testbed>"
                           VGM_ROVERD_BINARY="$<TARGET_FILE:vgm-roverd>"
                           VGM_GROUNDD_BINARY="$<TARGET_FILE:vgm-groundd>"
                           VGM_REVIEW_BINARY="$<TARGET_FILE:vgm-review>")
add_dependencies(review_window_tests vgm-testbed vgm-roverd vgm-groundd vgm-review)
vgm_add_warnings(review_window_tests)
# One process for the suite: the calibration sweep is set up once.
add_test(NAME ReviewWindow COMMAND review_window_tests)
set_tests_properties(ReviewWindow PROPERTIES LABELS client TIMEOUT 600
                     ENVIRONMENT "QT_QPA_PLATFORM=offscreen;${VGM_QT_LSAN};VGM_SCREENSHOT_DIR=${CMAKE_CURRENT_BINARY_DIR}/screenshots")
