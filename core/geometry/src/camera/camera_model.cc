#include "vgm/camera/camera_model.h"

#include <Eigen/Geometry>
#include <cmath>

namespace vgm {

int CameraModel::NumParams() const {
  switch (kind) {
    case CameraModelKind::kCahv:
      return 12;
    case CameraModelKind::kCahvor:
      return 18;
    case CameraModelKind::kCahvore:
      return cahvore_type == CahvoreType::kGeneral ? 22 : 21;
  }
  return 12;
}

void CameraModel::ToParams(double* p) const {
  const Eigen::Vector3d* vectors[] = {&c, &a, &h, &v, &o, &r, &e};
  for (int i = 0; i < 7; ++i) {
    for (int k = 0; k < 3; ++k) p[3 * i + k] = (*vectors[i])[k];
  }
  p[kParamLinearity] = kind == CameraModelKind::kCahvore ? linearity : 1.0;
}

void CameraModel::SetParams(const double* p) {
  Eigen::Vector3d* vectors[] = {&c, &a, &h, &v, &o, &r, &e};
  const int n = NumParams();
  for (int i = 0; i < 7 && 3 * i < n; ++i) {
    for (int k = 0; k < 3; ++k) (*vectors[i])[k] = p[3 * i + k];
  }
  if (n > kParamLinearity) linearity = p[kParamLinearity];
}

double CameraModel::Hs() const { return a.cross(h).norm(); }
double CameraModel::Hc() const { return a.dot(h); }
double CameraModel::Vs() const { return a.cross(v).norm(); }
double CameraModel::Vc() const { return a.dot(v); }

double CameraModel::Theta() const {
  // Angle from H' to V', negative when V' = A x H' (a right-handed, unskewed image), which is
  // how JPL files report it (Theta = -90 deg).
  const Eigen::Vector3d hp = (h - Hc() * a) / Hs();
  const Eigen::Vector3d vp = (v - Vc() * a) / Vs();
  return -std::atan2(a.dot(hp.cross(vp)), hp.dot(vp));
}

bool CameraModel::ContainsPixel(const Eigen::Vector2d& uv) const {
  return uv.x() >= -0.5 && uv.x() < width - 0.5 && uv.y() >= -0.5 && uv.y() < height - 0.5;
}

std::string KindName(const CameraModel& model) {
  switch (model.kind) {
    case CameraModelKind::kCahv:
      return "CAHV";
    case CameraModelKind::kCahvor:
      return "CAHVOR";
    case CameraModelKind::kCahvore:
      return "CAHVORE" + std::to_string(static_cast<int>(model.cahvore_type));
  }
  return "?";
}

}  // namespace vgm
