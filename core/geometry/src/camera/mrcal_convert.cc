#include "vgm/camera/mrcal_convert.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "vgm/io/text.h"

namespace vgm {

StatusOr<MrcalCamera> ToMrcal(const CameraModel& model) {
  if (!model.HasImageSize()) return InvalidInput("camera model has no image size; mrcal needs one");
  const double hs = model.Hs();
  const double vs = model.Vs();
  const double hc = model.Hc();
  const double vc = model.Vc();
  const Eigen::Vector3d hp = (model.h - hc * model.a) / hs;
  const Eigen::Vector3d vp = (model.v - vc * model.a) / vs;
  if (!(std::abs(hp.dot(vp)) < 1e-9)) {
    return InvalidInput("camera model has skew (H'.V' = " + FormatDouble(hp.dot(vp)) +
                        "); mrcal's intrinsics have none");
  }
  if (!(hp.cross(vp).dot(model.a) > 0.0)) {
    return InvalidInput("camera model's image is left-handed (H' x V' is opposite A)");
  }
  MrcalCamera out;
  out.width = model.width;
  out.height = model.height;
  out.R_RoverCam.col(0) = hp;
  out.R_RoverCam.col(1) = vp;
  out.R_RoverCam.col(2) = model.a;
  out.p_RoverCam = model.c;
  out.intrinsics = {hs, vs, hc, vc};
  const bool pinhole =
      model.kind == CameraModelKind::kCahv ||
      (model.kind == CameraModelKind::kCahvor && model.r.norm() < 1e-8);  // as mrcal reads it
  if (pinhole) {
    out.lensmodel = "LENSMODEL_PINHOLE";
    return out;
  }
  const Eigen::Vector3d o_cam = out.R_RoverCam.transpose() * model.o;
  const double alpha = std::atan2(o_cam.x(), o_cam.z());
  const double beta = std::asin(std::clamp(o_cam.y(), -1.0, 1.0));
  out.intrinsics.insert(out.intrinsics.end(), {alpha, beta, model.r[0], model.r[1], model.r[2]});
  if (model.kind == CameraModelKind::kCahvor) {
    out.lensmodel = "LENSMODEL_CAHVOR";
  } else {
    out.lensmodel = "LENSMODEL_CAHVORE_linearity=" + FormatDouble(model.linearity);
    out.intrinsics.insert(out.intrinsics.end(), {model.e[0], model.e[1], model.e[2]});
  }
  return out;
}

StatusOr<CameraModel> FromMrcal(const MrcalCamera& camera) {
  CameraModel model;
  model.width = camera.width;
  model.height = camera.height;
  size_t expected = 4;
  const std::string cahvore_prefix = "LENSMODEL_CAHVORE_linearity=";
  if (camera.lensmodel == "LENSMODEL_PINHOLE") {
    model.kind = CameraModelKind::kCahv;
  } else if (camera.lensmodel == "LENSMODEL_CAHVOR") {
    model.kind = CameraModelKind::kCahvor;
    expected = 9;
  } else if (camera.lensmodel.rfind(cahvore_prefix, 0) == 0) {
    const auto linearity = ParseDouble(camera.lensmodel.substr(cahvore_prefix.size()));
    if (!linearity || !std::isfinite(*linearity)) {
      return InvalidInput("mrcal lens model '" + camera.lensmodel + "': bad linearity");
    }
    model.kind = CameraModelKind::kCahvore;
    model.cahvore_type = CahvoreType::kGeneral;
    model.linearity = *linearity;
    expected = 12;
  } else {
    return InvalidInput("mrcal lens model '" + camera.lensmodel +
                        "' has no CAHV-family equivalent");
  }
  if (camera.intrinsics.size() != expected) {
    return InvalidInput(camera.lensmodel + " needs " + std::to_string(expected) +
                        " intrinsics, got " + std::to_string(camera.intrinsics.size()));
  }
  const Eigen::Matrix3d& r = camera.R_RoverCam;
  if (!((r.transpose() * r - Eigen::Matrix3d::Identity()).norm() < 1e-9 && r.determinant() > 0)) {
    return InvalidInput("mrcal extrinsics are not a rotation");
  }
  const auto& k = camera.intrinsics;
  model.c = camera.p_RoverCam;
  model.a = r.col(2);
  model.h = k[0] * r.col(0) + k[2] * model.a;
  model.v = k[1] * r.col(1) + k[3] * model.a;
  if (model.kind != CameraModelKind::kCahv) {
    const double alpha = k[4];
    const double beta = k[5];
    model.o = r * Eigen::Vector3d(std::sin(alpha) * std::cos(beta), std::sin(beta),
                                  std::cos(alpha) * std::cos(beta));
    model.r = Eigen::Vector3d(k[6], k[7], k[8]);
  }
  if (model.kind == CameraModelKind::kCahvore) model.e = Eigen::Vector3d(k[9], k[10], k[11]);
  return model;
}

}  // namespace vgm
