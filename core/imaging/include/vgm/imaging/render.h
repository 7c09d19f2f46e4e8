// Renders what a camera sees of the fiducial plate: geometrically exact through any CAHV, CAHVOR
// or CAHVORE model (a ray is cast through every pixel corner and intersected with the plate;
// inside a pixel the plate coordinates are interpolated bilinearly, which is exact to ~1e-4 px
// for any lens whose distortion changes on scales larger than a pixel), anti-aliased by 233
// samples per pixel on a Fibonacci lattice wherever the pattern changes inside the pixel, then
// blurred, exposed, given shot and read noise and quantised to 8, 12 or 16 bits.
//
// Everything is deterministic for RenderOptions::seed.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "vgm/camera/camera_model.h"
#include "vgm/common/status.h"
#include "vgm/imaging/fiducial.h"
#include "vgm/imaging/image.h"

namespace vgm {

struct RenderOptions {
  int bit_depth = 8;  // 8, 12 (in a 16-bit image with sBIT 12) or 16
  uint64_t seed = 1;
  double plate_side = kFiducialSide;  // m
  double black_albedo = 0.06;
  double white_albedo = 0.85;
  double back_albedo = 0.35;  // the unprinted back, seen when the plate faces away

  // Light: a radiance of 1 (white, fully lit) reaches `exposure` of full scale; brighter
  // pixels saturate, as a sensor does.
  double exposure = 0.8;
  // Relative change of the light on the plate per metre along the plate's x and y.
  Eigen::Vector2d gradient_per_m = Eigen::Vector2d::Zero();
  // A hard shadow edge across the plate: plate points (x, y) with
  // shadow_normal . (x, y) > shadow_offset are lit at shadow_factor.
  bool shadow = false;
  Eigen::Vector2d shadow_normal = Eigen::Vector2d::UnitX();
  double shadow_offset = 0;  // m
  double shadow_factor = 0.3;

  // Partial occlusion: a foreground object with a straight edge whose normal points at
  // occlusion_angle in the image hides this fraction of the plate's image area.
  double occlusion_fraction = 0;
  double occlusion_angle = 0;  // rad, from +u toward +v
  double occlusion_albedo = 0.25;

  // Background: fractal terrain texture and rocks; optionally the arm behind the plate, a tube
  // of arm_radius through arm_path_Rover.
  double terrain_albedo = 0.3;
  double terrain_contrast = 0.12;  // standard deviation of the albedo texture
  int rocks = 12;
  std::vector<Eigen::Vector3d> arm_path_Rover;
  double arm_radius = 0.03;  // m
  double arm_albedo = 0.45;

  // Optics and sensor.
  double blur_sigma_px = 0.7;
  double read_noise = 0.004;  // standard deviation, fraction of full scale
  double shot_noise = 0.01;   // standard deviation at full scale; grows as sqrt(signal)
};

struct Rendering {
  GrayImage image;
  std::optional<Eigen::Vector2d> uv_centre;  // the plate centre's exact image, if it projects
  bool facing = false;                       // the printed side faces the camera
  double plate_area_px = 0;                  // visible and hidden, before occlusion
  double occluded_fraction = 0;
};

// Fails (kInvalidInput) on options out of their ranges, naming the field.
StatusOr<Rendering> RenderFiducial(const CameraModel& camera, const Eigen::Isometry3d& X_RoverPlate,
                                   const RenderOptions& options);

// Imaging conditions drawn at random for sweeps: exposure, gradient, blur, noise and, with the
// given probabilities, a shadow edge across the plate and a partial occlusion up to max_occlusion.
struct ConditionRanges {
  double shadow_probability = 0.3;
  double occlusion_probability = 0.0;
  double max_occlusion = 0.3;
};
RenderOptions RandomConditions(std::mt19937_64& rng, const ConditionRanges& ranges = {});

}  // namespace vgm
