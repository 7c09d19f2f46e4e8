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

// A solid box, such as an arm link: X_RoverBox places its centre and axes, half_extent is its
// half-size along each axis (m). Boxes are drawn (RenderOptions::links_Rover) and cast shadows
// (Sun::casters_Rover).
struct SolidBox {
  Eigen::Isometry3d X_RoverBox = Eigen::Isometry3d::Identity();
  Eigen::Vector3d half_extent = Eigen::Vector3d::Zero();
};

// The sun: a disc of angular_radius toward to_sun_Rover. A plate point receives the share of the
// disc that its rays toward the sun reach past every caster, so a link's shadow has the penumbra
// the sun's size gives at the link's distance (wider the lower the sun, the rays being longer and
// more oblique). The light is ambient + (1 - ambient) cos(i) share, i the sun's incidence on the
// plate, so a low sun both dims the plate and softens its shadows' contrast.
struct Sun {
  Eigen::Vector3d to_sun_Rover = -Eigen::Vector3d::UnitZ();  // unit; the rover's z is down
  double angular_radius = 0.00306;  // rad: the sun's disc seen from Mars, at 1.52 AU
  double ambient = 0.3;             // the sky's share of the light on a plate facing the sun
  std::vector<SolidBox> casters_Rover;
};

// The share of the sun's disc seen from p_Rover past the casters: 1 lit, 0 in the umbra. The disc
// is sampled at kSunRays directions (a Fibonacci disc), so the share is a multiple of 1/kSunRays.
inline constexpr int kSunRays = 16;
double SunShare(const Sun& sun, const Eigen::Vector3d& p_Rover);
// The share of the plate (a side x side square in the plate frame's xy plane, sampled on a 12 x 12
// grid) that sees less than half the sun.
double ShadedShare(const Sun& sun, const Eigen::Isometry3d& X_RoverPlate, double side);

// A box from p0 to p1 (m), `width` across along the segment's unitOrthogonal() and `depth`
// along the third axis.
SolidBox BoxAlong(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double width, double depth);

// The arm's links at q: a box along each segment of the arm's skeleton
// (DhChain::SkeletonPoints) at least 1 cm long, `width` along the segment's unitOrthogonal() and
// `depth` along the third axis (m). The segment ending at the tool point is left out: it is the
// plate's mount, behind the plate.
std::vector<SolidBox> ArmLinkBoxes(const DhChain& chain, const Eigen::VectorXd& q, double width,
                                   double depth);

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
  // The sun and the boxes (the arm's links) that cast shadows on the plate; without it the
  // plate is lit evenly (apart from the gradient and the edge above).
  std::optional<Sun> sun;

  // Partial occlusion: a foreground object with a straight edge whose normal points at
  // occlusion_angle in the image hides this fraction of the plate's image area.
  double occlusion_fraction = 0;
  double occlusion_angle = 0;  // rad, from +u toward +v
  double occlusion_albedo = 0.25;

  // Background: fractal terrain texture and rocks.
  double terrain_albedo = 0.3;
  double terrain_contrast = 0.12;  // standard deviation of the albedo texture
  int rocks = 12;
  // Solid boxes in the scene, such as the arm's links (ArmLinkBoxes): drawn wherever they are
  // nearer the camera than the plate (hiding it there) or in front of the ground. Each face is
  // flat, lit by the sun at its incidence (the links do not shadow each other's faces) or without
  // a sun by a fixed light from above. Their edges are anti-aliased by 21 rays per pixel, the
  // rays interpolated from a grid every 4 px.
  std::vector<SolidBox> links_Rover;
  double link_albedo = 0.45;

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
  double occluded_fraction = 0;              // of plate_area_px, hidden by the occluder
  double links_hidden_fraction = 0;          // of plate_area_px, hidden by links_Rover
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
