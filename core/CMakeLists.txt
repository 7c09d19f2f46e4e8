# The math every part shares, in layers (docs/architecture.md); each links only what it needs.
#   vgm_geometry   frames, formats, cameras (T1's projection), the arm (T3), triangulation (T1)
#   vgm_imaging    grey images and PNG, the fiducial, the renderer, the detector, stereo matching
#   vgm_algorithms the corrections (T2 and the refits of T1 and T3): flight, HIPS, EPEC, DHTune...
#   vgm_sim        the simulated truth, the paper's protocol and its evaluation
# Each library has its own include/ (so a lower layer cannot include a higher one's headers) and
# src/. The one private header two layers share, the ceres::Jet glue for the camera templates,
# is geometry/ceres/ (vgm_jet_glue): Ceres stays out of every include/.
add_library(vgm_jet_glue INTERFACE)
target_include_directories(vgm_jet_glue INTERFACE geometry/ceres)
target_link_libraries(vgm_jet_glue INTERFACE Ceres::ceres)

add_library(vgm_geometry
  geometry/src/arm/arm_io.cc
  geometry/src/arm/dh_chain.cc
  geometry/src/arm/dh_template.cc
  geometry/src/camera/camera_model.cc
  geometry/src/camera/linearize.cc
  geometry/src/camera/model_io.cc
  geometry/src/camera/mrcal_convert.cc
  geometry/src/camera/projection.cc
  geometry/src/camera/projection_jacobians.cc
  geometry/src/common/display_text.cc
  geometry/src/common/plan_state.cc
  geometry/src/io/csv.cc
  geometry/src/io/dataset.cc
  geometry/src/io/grid.cc
  geometry/src/io/text.cc
  geometry/src/stereo/correction_vector.cc
  geometry/src/stereo/predicted_fiducial.cc
  geometry/src/stereo/stereo_outliers.cc
  geometry/src/stereo/triangulate.cc
)
add_library(vgm::geometry ALIAS vgm_geometry)
target_include_directories(vgm_geometry PUBLIC geometry/include PRIVATE geometry/src)
target_link_libraries(vgm_geometry PUBLIC Eigen3::Eigen
                      PRIVATE vgm_jet_glue nlohmann_json::nlohmann_json)
vgm_add_warnings(vgm_geometry)

add_library(vgm_imaging
  imaging/src/imaging/blurred_saddle.cc
  imaging/src/imaging/detect.cc
  imaging/src/imaging/epipolar_match.cc
  imaging/src/imaging/fiducial.cc
  imaging/src/imaging/image.cc
  imaging/src/imaging/render.cc
)
add_library(vgm::imaging ALIAS vgm_imaging)
target_include_directories(vgm_imaging PUBLIC imaging/include PRIVATE imaging/src)
target_link_libraries(vgm_imaging PUBLIC vgm::geometry PRIVATE ${OpenCV_LIBS} PkgConfig::PNG)
vgm_add_warnings(vgm_imaging)

add_library(vgm_algorithms
  algorithms/src/algorithms/algorithm.cc
  algorithms/src/algorithms/auto_select.cc
  algorithms/src/algorithms/baseline.cc
  algorithms/src/algorithms/dhtune.cc
  algorithms/src/algorithms/epec_interp.cc
  algorithms/src/algorithms/flight_epec.cc
  algorithms/src/algorithms/hips.cc
  algorithms/src/algorithms/joint.cc
)
add_library(vgm::algorithms ALIAS vgm_algorithms)
target_include_directories(vgm_algorithms PUBLIC algorithms/include PRIVATE algorithms/src)
target_link_libraries(vgm_algorithms PUBLIC vgm::geometry
                      PRIVATE vgm_jet_glue nlohmann_json::nlohmann_json)
vgm_add_warnings(vgm_algorithms)

add_library(vgm_sim
  sim/src/sim/collect.cc
  sim/src/sim/evaluate.cc
  sim/src/sim/imaging.cc
  sim/src/sim/simulated_truth.cc
)
add_library(vgm::sim ALIAS vgm_sim)
target_include_directories(vgm_sim PUBLIC sim/include PRIVATE sim/src)
target_link_libraries(vgm_sim PUBLIC vgm::algorithms vgm::imaging vgm::geometry
                      PRIVATE nlohmann_json::nlohmann_json)
vgm_add_warnings(vgm_sim)

# Everything above, for the tools and tests that use it all (the vgm command line).
add_library(vgm_core INTERFACE)
add_library(vgm::core ALIAS vgm_core)
target_link_libraries(vgm_core INTERFACE vgm::sim vgm::algorithms vgm::imaging vgm::geometry)
