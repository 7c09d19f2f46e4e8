# vgm_hw: the arm controller (Modbus TCP driver, simulated joints and their §7 server) and the
# stereo cameras (vgm-testbed's rendered pair; OpenCV VideoCapture as a module loaded on demand).
add_library(vgm_hw
  src/arm_controller.cc
  src/joint_simulator.cc
  src/modbus_arm_controller.cc
  src/modbus_controller_server.cc
  src/testbed_camera.cc
  src/video_capture_loader.cc
)
add_library(vgm::hw ALIAS vgm_hw)
target_include_directories(vgm_hw PUBLIC include)
target_link_libraries(vgm_hw PUBLIC vgm::core PRIVATE vgm::proto PkgConfig::MODBUS ${CMAKE_DL_LIBS})
vgm_add_warnings(vgm_hw)

# The VideoCapture cameras, the module vgm-roverd loads when its configuration asks for them.
add_library(vgm_video_capture MODULE src/video_capture_camera.cc)
target_include_directories(vgm_video_capture PRIVATE include)
target_link_libraries(vgm_video_capture PRIVATE vgm::core opencv_core opencv_imgproc
                      opencv_imgcodecs opencv_videoio)
vgm_add_warnings(vgm_video_capture)

# vgm-testbed: the simulated physical world in its own process.
add_executable(vgm-testbed testbed/main.cc)
target_link_libraries(vgm-testbed PRIVATE vgm::hw vgm::core vgm::proto CLI11::CLI11)
vgm_add_warnings(vgm-testbed)
