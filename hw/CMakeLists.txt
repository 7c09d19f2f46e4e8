# vgm_hw: the flight-side drivers: the arm controller interface and its Modbus TCP driver, and
# the stereo cameras (a camera service reached over gRPC, such as vgm-testbed's rendered pair;
# OpenCV VideoCapture as a module loaded on demand). Nothing here depends on the simulator.
add_library(vgm_hw
  src/arm_controller.cc
  src/modbus_arm_controller.cc
  src/testbed_camera.cc
  src/video_capture_loader.cc
)
add_library(vgm::hw ALIAS vgm_hw)
target_include_directories(vgm_hw PUBLIC include)
target_link_libraries(vgm_hw PUBLIC vgm::geometry vgm::proto PRIVATE PkgConfig::MODBUS ${CMAKE_DL_LIBS})
vgm_add_warnings(vgm_hw)

# The VideoCapture cameras, the module vgm-roverd loads when its configuration asks for them.
add_library(vgm_video_capture MODULE src/video_capture_camera.cc)
target_include_directories(vgm_video_capture PRIVATE include)
target_link_libraries(vgm_video_capture PRIVATE vgm::geometry opencv_core opencv_imgproc
                      opencv_imgcodecs opencv_videoio)
vgm_add_warnings(vgm_video_capture)

# vgm_testbed: the simulated world's hardware: joints moving a simulated truth, the in-process
# controller twin, and the docs/interfaces.md §7 Modbus TCP server in front of them.
add_library(vgm_testbed testbed/src/joint_simulator.cc testbed/src/modbus_controller_server.cc)
add_library(vgm::testbed ALIAS vgm_testbed)
target_include_directories(vgm_testbed PUBLIC testbed/include)
target_link_libraries(vgm_testbed PUBLIC vgm::hw vgm::sim PRIVATE PkgConfig::MODBUS)
vgm_add_warnings(vgm_testbed)

# vgm-testbed: the simulated physical world in its own process.
add_executable(vgm-testbed testbed/main.cc)
target_link_libraries(vgm-testbed PRIVATE vgm::testbed vgm::hw vgm::sim vgm::imaging vgm::proto vgm::rpc
                      CLI11::CLI11)
vgm_add_warnings(vgm-testbed)
