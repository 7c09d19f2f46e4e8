add_executable(vgm main.cc geometry_verbs.cc demo_verb.cc science_verbs.cc imaging_verbs.cc)
target_link_libraries(vgm PRIVATE vgm::core CLI11::CLI11 nlohmann_json::nlohmann_json)
vgm_add_warnings(vgm)
