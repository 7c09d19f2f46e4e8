# The math every part shares, in layers (docs/architecture.md); each links only what it needs.
#   vgm_geometry   frames, formats, cameras (T1's projection), the arm (T3), triangulation (T1)
#   vgm_imaging    grey images and PNG, the fiducial, the renderer, the detector, stereo matching
#   vgm_algorithms the corrections (T2 and the refits of T1 and T3): flight, HIPS, EPEC, DHTune...
#   vgm_sim        the simulated truth, the paper's protocol and its evaluation
# Private headers shared between the layers live in src/ (Ceres stays out of include/).
add_library(vgm_geometry
  src/arm/arm_io.cc
  src/arm/dh_chain.cc
  src/arm/dh_template.cc
  src/camera/camera_model.cc
  src/camera/linearize.cc
  src/camera/model_io.cc
  src/camera/mrcal_convert.cc
  src/camera/projection.cc
  src/camera/projection_jacobians.cc
  src/common/display_text.cc
  src/common/plan_state.cc
  src/io/csv.cc
  src/io/dataset.cc
  src/io/grid.cc
  src/io/text.cc
  src/stereo/correction_vector.cc
  src/stereo/predicted_fiducial.cc
  src/stereo/triangulate.cc
)
add_library(vgm::geometry ALIAS vgm_geometry)
target_include_directories(vgm_geometry PUBLIC include PRIVATE src)
target_link_libraries(vgm_geometry PUBLIC Eigen3::Eigen
                      PRIVATE Ceres::ceres nlohmann_json::nlohmann_json)
vgm_add_warnings(vgm_geometry)

add_library(vgm_imaging
  src/imaging/blurred_saddle.cc
  src/imaging/detect.cc
  src/imaging/epipolar_match.cc
  src/imaging/fiducial.cc
  src/imaging/image.cc
  src/imaging/render.cc
)
add_library(vgm::imaging ALIAS vgm_imaging)
target_include_directories(vgm_imaging PUBLIC include PRIVATE src)
target_link_libraries(vgm_imaging PUBLIC vgm::geometry PRIVATE ${OpenCV_LIBS} PkgConfig::PNG)
vgm_add_warnings(vgm_imaging)

add_library(vgm_algorithms
  src/algorithms/algorithm.cc
  src/algorithms/auto_select.cc
  src/algorithms/baseline.cc
  src/algorithms/dhtune.cc
  src/algorithms/epec_interp.cc
  src/algorithms/flight_epec.cc
  src/algorithms/hips.cc
  src/algorithms/joint.cc
)
add_library(vgm::algorithms ALIAS vgm_algorithms)
target_include_directories(vgm_algorithms PUBLIC include PRIVATE src)
target_link_libraries(vgm_algorithms PUBLIC vgm::geometry
                      PRIVATE Ceres::ceres nlohmann_json::nlohmann_json)
vgm_add_warnings(vgm_algorithms)

add_library(vgm_sim
  src/sim/collect.cc
  src/sim/evaluate.cc
  src/sim/imaging.cc
  src/sim/simulated_truth.cc
)
add_library(vgm::sim ALIAS vgm_sim)
target_include_directories(vgm_sim PUBLIC include PRIVATE src)
target_link_libraries(vgm_sim PUBLIC vgm::algorithms vgm::imaging vgm::geometry
                      PRIVATE nlohmann_json::nlohmann_json)
vgm_add_warnings(vgm_sim)

# Everything above, for the tools and tests that use it all (the vgm command line).
add_library(vgm_core INTERFACE)
add_library(vgm::core ALIAS vgm_core)
target_link_libraries(vgm_core INTERFACE vgm::sim vgm::algorithms vgm::imaging vgm::geometry)
