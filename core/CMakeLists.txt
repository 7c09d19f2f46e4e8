# vgm_core: the math every part shares (cameras, stereo, kinematics) and its file formats.
add_library(vgm_core
  src/camera/camera_model.cc
  src/camera/linearize.cc
  src/camera/model_io.cc
  src/camera/mrcal_convert.cc
  src/camera/projection.cc
  src/camera/projection_jacobians.cc
  src/stereo/triangulate.cc
  src/imaging/epipolar_match.cc
  src/arm/dh_chain.cc
  src/arm/arm_io.cc
  src/arm/dh_template.cc
  src/algorithms/algorithm.cc
  src/algorithms/auto_select.cc
  src/common/plan_state.cc
  src/stereo/correction_vector.cc
  src/io/dataset.cc
  src/algorithms/dhtune.cc
  src/algorithms/epec_interp.cc
  src/sim/evaluate.cc
  src/algorithms/flight_epec.cc
  src/algorithms/hips.cc
  src/algorithms/joint.cc
  src/sim/collect.cc
  src/io/grid.cc
  src/sim/imaging.cc
  src/sim/simulated_truth.cc
  src/imaging/detect.cc
  src/imaging/fiducial.cc
  src/imaging/image.cc
  src/imaging/render.cc
  src/io/csv.cc
  src/io/text.cc
)
add_library(vgm::core ALIAS vgm_core)
target_include_directories(vgm_core PUBLIC include PRIVATE src)
target_link_libraries(vgm_core PUBLIC Eigen3::Eigen PRIVATE Ceres::ceres nlohmann_json::nlohmann_json
                      ${OpenCV_LIBS} PkgConfig::PNG)
vgm_add_warnings(vgm_core)
