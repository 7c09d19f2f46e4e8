add_subdirectory(core)
add_subdirectory(tools)
add_subdirectory(rover)
add_subdirectory(hw)
add_subdirectory(storage)
add_subdirectory(proto)
add_subdirectory(server)
add_subdirectory(ground_client)
add_subdirectory(fuzz)

# The includes follow docs/architecture.md's arrows (the compiler refuses an include up a core
# layer; this checks the libraries above the core too, and names the line).
add_test(NAME LayersFollowTheArrows
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/checks/layers.py ${PROJECT_SOURCE_DIR})
set_tests_properties(LayersFollowTheArrows PROPERTIES LABELS tools TIMEOUT 60)

# deploy/systemd's units, verified by systemd-analyze against the binaries just built.
add_test(NAME SystemdUnitsVerifyWithTheirHardening
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deploy/systemd_units_test.sh ${PROJECT_SOURCE_DIR}
                 ${PROJECT_BINARY_DIR})
set_tests_properties(SystemdUnitsVerifyWithTheirHardening PROPERTIES LABELS tools TIMEOUT 120)
