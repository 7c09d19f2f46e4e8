# Fuzz targets for every reader that meets outside bytes (docs/security.md). In the ordinary
# build each is linked with replay_main.cc and ctest replays its corpus (corpus/<target>/),
# under the sanitizers in the ASan build; with -DVGM_FUZZ=ON (clang) each is a libFuzzer
# program: deploy/fuzz.sh SECONDS builds and runs them all.
set(VGM_FUZZ_CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
set(VGM_FUZZ_CI_S 4 CACHE STRING "seconds each fuzz target's corpus is mutated in ctest")
function(vgm_fuzz_target name)
  if(VGM_FUZZ)
    add_executable(fuzz_${name} fuzz_${name}.cc)
    target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(fuzz_${name} fuzz_${name}.cc replay_main.cc)
    add_test(NAME Fuzz.${name}.ReplaysItsCorpus
             COMMAND fuzz_${name} ${VGM_FUZZ_CORPUS}/${name})
    set_tests_properties(Fuzz.${name}.ReplaysItsCorpus PROPERTIES LABELS fuzz TIMEOUT 120)
    # CI's bounded fuzzing: the corpus mutated for VGM_FUZZ_CI_S seconds (replay_main.cc).
    add_test(NAME Fuzz.${name}.SurvivesMutatedInputsForABoundedTime
             COMMAND fuzz_${name} ${VGM_FUZZ_CORPUS}/${name})
    set_tests_properties(Fuzz.${name}.SurvivesMutatedInputsForABoundedTime PROPERTIES
                         LABELS fuzz TIMEOUT 120
                         ENVIRONMENT "VGM_FUZZ_MUTATE_S=${VGM_FUZZ_CI_S};VGM_FUZZ_LAST=${CMAKE_CURRENT_BINARY_DIR}/last_${name}")
  endif()
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
  target_compile_definitions(fuzz_${name} PRIVATE VGM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  vgm_add_warnings(fuzz_${name})
endfunction()

vgm_fuzz_target(camera_model vgm::geometry)
vgm_fuzz_target(arm_model vgm::geometry)
vgm_fuzz_target(samples vgm::geometry)
vgm_fuzz_target(png vgm::imaging)
vgm_fuzz_target(signed_plan vgm::plan)
vgm_fuzz_target(ground_config vgm::server)
vgm_fuzz_target(rover_config vgm::rover)
vgm_fuzz_target(modbus_reply vgm::hw)
# The ground server's handlers, through the real vgm-groundd (tests/support/ground_harness.h).
vgm_fuzz_target(ground_rpc vgm::proto vgm::plan vgm::geometry nlohmann_json::nlohmann_json)
target_include_directories(fuzz_ground_rpc PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(fuzz_ground_rpc PRIVATE
                           VGM_GROUNDD_BINARY="$<TARGET_FILE:vgm-groundd>")
add_dependencies(fuzz_ground_rpc vgm-groundd)
# The rover daemon's handlers, through the real vgm-roverd and vgm-testbed
# (tests/support/rover_harness.h).
vgm_fuzz_target(rover_rpc vgm::proto vgm::plan vgm::geometry nlohmann_json::nlohmann_json)
target_include_directories(fuzz_rover_rpc PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(fuzz_rover_rpc PRIVATE
                           VGM_TESTBED_BINARY="$<TARGET_FILE:vgm-testbed>"
                           VGM_ROVERD_BINARY="$<TARGET_FILE:vgm-roverd>")
add_dependencies(fuzz_rover_rpc vgm-testbed vgm-roverd)
