// The JPL camera models CAHV, CAHVOR and CAHVORE (types 1, 2, 3): one value type for all.
//
// Every vector is in the rover frame (x forward, y right, z down), C in metres, H and V in
// pixels. The parameters flatten into one array in the fixed order C A H V O R E linearity, so
// the projection template and Ceres see the same layout (see projection.h).
//
// Frames, units, pixel convention and names: docs/conventions.md.
#pragma once

#include <Eigen/Core>
#include <string>

namespace vgm {

enum class CameraModelKind { kCahv, kCahvor, kCahvore };

// CAHVORE's model type: it fixes the linearity (1, 0) or takes it from the file (general).
enum class CahvoreType { kPerspective = 1, kFisheye = 2, kGeneral = 3 };

// Indices into the flat parameter array.
inline constexpr int kParamC = 0;
inline constexpr int kParamA = 3;
inline constexpr int kParamH = 6;
inline constexpr int kParamV = 9;
inline constexpr int kParamO = 12;
inline constexpr int kParamR = 15;
inline constexpr int kParamE = 18;
inline constexpr int kParamLinearity = 21;
inline constexpr int kMaxCameraParams = 22;

struct CameraModel {
  CameraModelKind kind = CameraModelKind::kCahv;
  CahvoreType cahvore_type = CahvoreType::kGeneral;  // CAHVORE only
  double linearity = 1.0;                            // CAHVORE only; 1 for type 1, 0 for type 2
  int width = 0;                                     // image size in pixels; 0 x 0 when the
  int height = 0;                                    // file had no Dimensions (older T/P files)
  Eigen::Vector3d c = Eigen::Vector3d::Zero();       // focal centre (m)
  Eigen::Vector3d a = Eigen::Vector3d::UnitX();      // unit pointing axis
  Eigen::Vector3d h = Eigen::Vector3d::Zero();       // horizontal vector (px)
  Eigen::Vector3d v = Eigen::Vector3d::Zero();       // vertical vector (px)
  Eigen::Vector3d o = Eigen::Vector3d::UnitX();      // unit optical axis (CAHVOR, CAHVORE)
  Eigen::Vector3d r = Eigen::Vector3d::Zero();       // radial distortion (CAHVOR, CAHVORE)
  Eigen::Vector3d e = Eigen::Vector3d::Zero();       // entrance-pupil motion (CAHVORE)

  // Number of leading entries of the flat parameter array this kind uses: CAHV 12, CAHVOR 18,
  // CAHVORE 21, and 22 for a general CAHVORE, whose linearity is a parameter too.
  int NumParams() const;
  // Writes all kMaxCameraParams entries (unused ones as the defaults above).
  void ToParams(double* params) const;
  // Reads the first NumParams() entries; kind, type and size stay as they are.
  void SetParams(const double* params);

  // The image-geometry summary JPL tools print (cmod_cahv_internal): scales and centres in px.
  double Hs() const;
  double Hc() const;
  double Vs() const;
  double Vc() const;
  // Angle between the image axes H' and V' (rad); -pi/2 for a camera without skew.
  double Theta() const;

  // Projection needs only C, A, H, V (O, R, E); pixel-range checks need the image size.
  bool HasImageSize() const { return width > 0 && height > 0; }
  // False for every pixel when the size is unknown: check HasImageSize() first (RequireImageSize).
  bool ContainsPixel(const Eigen::Vector2d& uv) const;
};

// "CAHV", "CAHVOR", "CAHVORE1".."CAHVORE3".
std::string KindName(const CameraModel& model);

}  // namespace vgm
