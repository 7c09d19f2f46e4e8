# vgmctl: the planners' and scientists' command line to vgm-groundd.
add_executable(vgmctl src/main.cc)
target_link_libraries(vgmctl PRIVATE vgm::plan vgm::proto CLI11::CLI11)
vgm_add_warnings(vgmctl)
