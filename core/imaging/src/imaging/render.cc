#include "vgm/imaging/render.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "vgm/camera/projection.h"
#include "vgm/io/text.h"

namespace vgm {
namespace {

// A rank-1 Fibonacci lattice: 233 well-spread samples whose projections on both axes are all
// distinct, so an edge at any angle, axis-aligned included, is resolved to 1/233 of a pixel.
constexpr int kSamples = 233;
constexpr int kGenerator = 144;

Status CheckBoxes(const std::string& field, const std::vector<SolidBox>& boxes) {
  for (size_t i = 0; i < boxes.size(); ++i) {
    const SolidBox& box = boxes[i];
    if (!(box.half_extent.minCoeff() >= 0 && box.half_extent.allFinite() &&
          box.X_RoverBox.matrix().allFinite())) {
      return InvalidInput("render option " + field + "[" + std::to_string(i) +
                          "] has a negative, infinite or undefined size or pose");
    }
  }
  return Status::Ok();
}

Status CheckOptions(const RenderOptions& o) {
  auto out_of = [](const char* field, double value, const std::string& range) {
    return InvalidInput(std::string("render option ") + field + " = " + FormatDouble(value) +
                        " is outside " + range);
  };
  if (o.bit_depth != 8 && o.bit_depth != 12 && o.bit_depth != 16) {
    return out_of("bit_depth", o.bit_depth, "{8, 12, 16}");
  }
  if (!(o.plate_side > 0)) return out_of("plate_side", o.plate_side, "(0, inf) m");
  for (auto [name, value] : {std::pair{"black_albedo", o.black_albedo},
                             {"white_albedo", o.white_albedo},
                             {"back_albedo", o.back_albedo},
                             {"occlusion_albedo", o.occlusion_albedo},
                             {"terrain_albedo", o.terrain_albedo},
                             {"link_albedo", o.link_albedo},
                             {"shadow_factor", o.shadow_factor}}) {
    if (!(value >= 0 && value <= 1)) return out_of(name, value, "[0, 1]");
  }
  if (!(o.exposure > 0)) return out_of("exposure", o.exposure, "(0, inf)");
  if (!(o.occlusion_fraction >= 0 && o.occlusion_fraction < 1)) {
    return out_of("occlusion_fraction", o.occlusion_fraction, "[0, 1)");
  }
  if (!(o.terrain_contrast >= 0)) return out_of("terrain_contrast", o.terrain_contrast, "[0, inf)");
  if (o.rocks < 0) return out_of("rocks", o.rocks, "[0, inf)");
  if (!(o.blur_sigma_px >= 0 && o.blur_sigma_px <= 20)) {
    return out_of("blur_sigma_px", o.blur_sigma_px, "[0, 20] px");
  }
  if (!(o.read_noise >= 0)) return out_of("read_noise", o.read_noise, "[0, inf)");
  if (!(o.shot_noise >= 0)) return out_of("shot_noise", o.shot_noise, "[0, inf)");
  if (!o.gradient_per_m.allFinite())
    return InvalidInput("render option gradient_per_m is not finite");
  if (o.shadow && !(o.shadow_normal.norm() > 0)) {
    return InvalidInput("render option shadow_normal is zero");
  }
  if (o.sun) {
    if (!(o.sun->to_sun_Rover.allFinite() && o.sun->to_sun_Rover.norm() > 0)) {
      return InvalidInput("render option sun.to_sun_Rover is zero or not finite");
    }
    if (!(o.sun->angular_radius >= 0 && o.sun->angular_radius < 0.1)) {
      return out_of("sun.angular_radius", o.sun->angular_radius, "[0, 0.1) rad");
    }
    if (!(o.sun->ambient >= 0 && o.sun->ambient <= 1)) {
      return out_of("sun.ambient", o.sun->ambient, "[0, 1]");
    }
    VGM_RETURN_IF_ERROR(CheckBoxes("sun.casters_Rover", o.sun->casters_Rover));
  }
  return CheckBoxes("links_Rover", o.links_Rover);
}

// Fractal (1/f-like) terrain albedo: white noise on ever finer lattices, each upsampled onto the
// next, so the cost is one full-size resize.
void PaintTerrain(const RenderOptions& o, cv::RNG& rng, cv::Mat* radiance) {
  const int w = radiance->cols, h = radiance->rows;
  cv::Mat acc;
  double amplitude = 1.0;
  for (int spacing = 128; spacing >= 2; spacing /= 2) {
    cv::Mat level((h + spacing - 1) / spacing + 2, (w + spacing - 1) / spacing + 2, CV_32F);
    rng.fill(level, cv::RNG::NORMAL, 0.0, amplitude);
    if (!acc.empty()) {
      cv::Mat up;
      cv::resize(acc, up, level.size(), 0, 0, cv::INTER_LINEAR);
      level += up;
    }
    acc = level;
    amplitude *= 0.6;
  }
  cv::resize(acc, *radiance, cv::Size(w, h), 0, 0, cv::INTER_LINEAR);  // into place
  cv::Scalar mean, stddev;
  cv::meanStdDev(*radiance, mean, stddev);
  const double scale = stddev[0] > 0 ? o.terrain_contrast / stddev[0] : 0.0;
  for (int v = 0; v < h; ++v) {
    float* row = radiance->ptr<float>(v);
    const double light = 0.85 + 0.3 * v / h;  // nearer ground, lower in the image, is brighter
    for (int u = 0; u < w; ++u) {
      row[u] = static_cast<float>(
          std::clamp(o.terrain_albedo + scale * (row[u] - mean[0]), 0.02, 1.0) * light);
    }
  }
}

// Rocks: shaded ellipsoids with a cast shadow, lit from a direction in the image.
void PaintRocks(const RenderOptions& o, cv::RNG& rng, cv::Mat* radiance) {
  const int w = radiance->cols, h = radiance->rows;
  const double sun = rng.uniform(0.0, 2 * M_PI);
  const Eigen::Vector2d s(std::cos(sun), std::sin(sun));
  for (int k = 0; k < o.rocks; ++k) {
    const Eigen::Vector2d c(rng.uniform(0.0, double(w)), rng.uniform(0.0, double(h)));
    const double a = rng.uniform(4.0, 0.06 * std::max(w, h) + 4.0);
    const double b = a * rng.uniform(0.5, 1.0);
    const double angle = rng.uniform(0.0, M_PI);
    const double albedo = std::clamp(o.terrain_albedo + rng.uniform(-0.12, 0.15), 0.02, 1.0);
    const Eigen::Vector2d e1(std::cos(angle), std::sin(angle)), e2(-e1.y(), e1.x());
    const double reach = 1.8 * a;
    for (int v = std::max(0, int(c.y() - reach)); v < std::min(h, int(c.y() + reach) + 1); ++v) {
      float* row = radiance->ptr<float>(v);
      for (int u = std::max(0, int(c.x() - reach)); u < std::min(w, int(c.x() + reach) + 1); ++u) {
        const Eigen::Vector2d d = Eigen::Vector2d(u, v) - c;
        const double x = d.dot(e1) / a, y = d.dot(e2) / b;
        const double r2 = x * x + y * y;
        if (r2 < 1) {
          const double z = std::sqrt(1 - r2);
          const Eigen::Vector2d n2 = x * e1 + y * e2;
          const double shade = std::clamp(0.35 + 0.65 * (0.5 * z - n2.dot(s)), 0.15, 1.2);
          row[u] = static_cast<float>(albedo * shade);
        } else {
          const Eigen::Vector2d ds = d + 0.7 * a * s;  // shadow falls away from the light
          const double xs = ds.dot(e1) / a, ys = ds.dot(e2) / b;
          if (xs * xs + ys * ys < 1) row[u] *= 0.55f;
        }
      }
    }
  }
}

// Whether the ray o + t d, t > 0, meets the box |x_i| <= half_i (slab test); if so *t_in is where
// it enters (0 when o is inside) and *axis the axis of the face it enters by (-1 inside).
bool EntersBox(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& half,
               double* t_in = nullptr, int* axis = nullptr) {
  double t_enter = 0, t_out = std::numeric_limits<double>::infinity();
  int enter_axis = -1;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d[i]) < 1e-15) {
      if (std::abs(o[i]) > half[i]) return false;
      continue;
    }
    double t1 = (-half[i] - o[i]) / d[i], t2 = (half[i] - o[i]) / d[i];
    if (t1 > t2) std::swap(t1, t2);
    if (t1 > t_enter) {
      t_enter = t1;
      enter_axis = i;
    }
    t_out = std::min(t_out, t2);
    if (t_enter > t_out) return false;
  }
  if (t_in) *t_in = t_enter;
  if (axis) *axis = enter_axis;
  return true;
}

// The sun's rays and its casters, each ray turned into each caster's frame once, so that a point's
// share of the sun costs one slab test per ray and caster.
class SunShadows {
 public:
  explicit SunShadows(const Sun& sun) {
    const Eigen::Vector3d s = sun.to_sun_Rover.normalized();
    const Eigen::Vector3d e1 = s.unitOrthogonal(), e2 = s.cross(e1);
    std::array<Eigen::Vector3d, kSunRays> rays_Rover;
    for (int k = 0; k < kSunRays; ++k) {
      const double r = sun.angular_radius * std::sqrt((k + 0.5) / kSunRays);
      const double phi = 2.399963229728653 * k;  // the golden angle
      rays_Rover[size_t(k)] =
          (s + std::tan(r) * (std::cos(phi) * e1 + std::sin(phi) * e2)).normalized();
    }
    for (const SolidBox& caster : sun.casters_Rover) {
      Box box{caster.X_RoverBox.inverse(), caster.half_extent, {}};
      for (int k = 0; k < kSunRays; ++k) {
        box.rays_Box[size_t(k)] = box.X_BoxRover.linear() * rays_Rover[size_t(k)];
      }
      boxes_.push_back(box);
    }
  }

  double Share(const Eigen::Vector3d& p_Rover) const {
    std::array<bool, kSunRays> blocked{};
    for (const Box& box : boxes_) {
      const Eigen::Vector3d o = box.X_BoxRover * p_Rover;
      for (int k = 0; k < kSunRays; ++k) {
        if (!blocked[size_t(k)])
          blocked[size_t(k)] = EntersBox(o, box.rays_Box[size_t(k)], box.half);
      }
    }
    return double(std::count(blocked.begin(), blocked.end(), false)) / kSunRays;
  }

 private:
  struct Box {
    Eigen::Isometry3d X_BoxRover;
    Eigen::Vector3d half;
    std::array<Eigen::Vector3d, kSunRays> rays_Box;
  };

  std::vector<Box> boxes_;
};

// The light at a plate point: the part of the plate there (0 off it, 1 black, 2 white, 3 the back)
// and the light's state above it (4: behind the shadow edge; 8: in the sun's umbra; 16: in its
// penumbra), so that a pixel whose four corners share a label without 16 lies wholly inside one
// piece of one light; and the factor of that light, but for the smooth gradient.
struct Spot {
  int label = 0;
  double light = 1;
};

// Where a pixel corner's ray meets the plate plane, in plate coordinates, and the light there:
// each corner is shared by four pixels, and with the sun its light costs a ray per caster.
struct Corner {
  bool valid = false;
  double x = 0, y = 0;
  Spot spot;
};

class PlateLight {
 public:
  PlateLight(const RenderOptions& o, const Eigen::Isometry3d& X_RoverPlate, bool facing)
      : o_(o), X_RoverPlate_(X_RoverPlate), facing_(facing) {
    if (o.sun) {
      shadows_.emplace(*o.sun);
      const Eigen::Vector3d n_seen = (facing ? 1.0 : -1.0) * X_RoverPlate.linear().col(2);
      cos_incidence_ = std::max(0.0, n_seen.dot(o.sun->to_sun_Rover.normalized()));
    }
  }

  Spot At(double x, double y) const {
    const PlateRegion region = PlateRegionAt(x, y, o_.plate_side);
    if (region == PlateRegion::kOff) return {0, 1};
    Spot spot{!facing_ ? 3 : region == PlateRegion::kBlack ? 1 : 2, 1};
    if (o_.shadow && o_.shadow_normal.x() * x + o_.shadow_normal.y() * y > o_.shadow_offset) {
      spot.label += 4;
      spot.light = o_.shadow_factor;
    }
    if (shadows_) {
      // Without direct sun (the seen side faces away) the plate is evenly in the sky's light.
      const double share =
          cos_incidence_ > 0 ? shadows_->Share(X_RoverPlate_ * Eigen::Vector3d(x, y, 0)) : 0.0;
      spot.label += share == 0 ? 8 : share < 1 ? 16 : 0;
      spot.light *= o_.sun->ambient + (1 - o_.sun->ambient) * cos_incidence_ * share;
    }
    return spot;
  }

  double Radiance(const Spot& spot, double x, double y) const {
    const int part = spot.label & 3;
    const double albedo = part == 1   ? o_.black_albedo
                          : part == 2 ? o_.white_albedo
                                      : o_.back_albedo;
    const double light = std::max(0.0, 1 + o_.gradient_per_m.x() * x + o_.gradient_per_m.y() * y);
    return albedo * (light * spot.light);
  }

 private:
  const RenderOptions& o_;
  Eigen::Isometry3d X_RoverPlate_;
  bool facing_;
  std::optional<SunShadows> shadows_;
  double cos_incidence_ = 0;
};

// Rays through pixel positions every kStep px over a rectangle, interpolated bilinearly in
// between, so that a pixel's ray costs a few multiplications instead of an unprojection.
class RayGrid {
 public:
  static constexpr int kStep = 4;

  RayGrid(const CameraModel& camera, double u_min, double v_min, double u_max, double v_max)
      : u_min_(u_min),
        v_min_(v_min),
        nu_(std::max(2, int(std::ceil((u_max - u_min) / kStep)) + 1)),
        nv_(std::max(2, int(std::ceil((v_max - v_min) / kStep)) + 1)),
        nodes_(size_t(nu_) * size_t(nv_)) {
    for (int j = 0; j < nv_; ++j) {
      for (int i = 0; i < nu_; ++i) {
        const auto ray = PixelToRay(camera, Eigen::Vector2d(u_min + i * kStep, v_min + j * kStep));
        if (ray.ok()) nodes_[size_t(j) * size_t(nu_) + size_t(i)] = {true, ray.value()};
      }
    }
  }

  // The ray through (u, v) in the rectangle; false where a neighbouring node has none.
  bool At(double u, double v, Ray* ray) const {
    const double x = (u - u_min_) / kStep, y = (v - v_min_) / kStep;
    const int i = std::clamp(int(std::floor(x)), 0, nu_ - 2);
    const int j = std::clamp(int(std::floor(y)), 0, nv_ - 2);
    const double a = x - i, b = y - j;
    const size_t k = size_t(j) * size_t(nu_) + size_t(i);
    const Node* corner[4] = {&nodes_[k], &nodes_[k + 1], &nodes_[k + size_t(nu_)],
                             &nodes_[k + size_t(nu_) + 1]};
    const double weight[4] = {(1 - a) * (1 - b), a * (1 - b), (1 - a) * b, a * b};
    ray->origin_Rover.setZero();
    ray->direction_Rover.setZero();
    for (int c = 0; c < 4; ++c) {
      if (!corner[c]->valid) return false;
      ray->origin_Rover += weight[c] * corner[c]->ray.origin_Rover;
      ray->direction_Rover += weight[c] * corner[c]->ray.direction_Rover;
    }
    ray->direction_Rover.normalize();
    return true;
  }

 private:
  struct Node {
    bool valid = false;
    Ray ray;
  };
  double u_min_, v_min_;
  int nu_, nv_;
  std::vector<Node> nodes_;
};

// The pixels [u0, u1] x [v0, v1] of an image.
struct PixelRect {
  int u0 = 0, v0 = 0, u1 = -1, v1 = -1;
  bool Contains(int u, int v) const { return u >= u0 && u <= u1 && v >= v0 && v <= v1; }
  bool Empty() const { return u0 > u1 || v0 > v1; }
};

// The pixels of a w x h image within 2 px of [umin, umax] x [vmin, vmax]. The bounds are clamped
// to just outside the image before they become integers.
PixelRect RectAround(double umin, double umax, double vmin, double vmax, int w, int h) {
  auto pixel = [](double x, double limit) { return int(std::clamp(x, -4.0, limit + 4.0)); };
  return {std::max(0, pixel(std::floor(umin), w) - 2), std::max(0, pixel(std::floor(vmin), h) - 2),
          std::min(w - 1, pixel(std::ceil(umax), w) + 2),
          std::min(h - 1, pixel(std::ceil(vmax), h) + 2)};
}

// Where a ray meets the plate's plane ahead of its origin: the distance along the ray and the
// point in plate coordinates; none when the ray runs parallel to the plane or meets it behind.
struct PlaneHit {
  double t = 0;
  Eigen::Vector3d p_Plate;
};
std::optional<PlaneHit> MeetPlatePlane(const Eigen::Isometry3d& X_RoverPlate, const Ray& ray) {
  const Eigen::Matrix3d R = X_RoverPlate.linear();
  const Eigen::Vector3d p0 = X_RoverPlate.translation();
  const double denominator = R.col(2).dot(ray.direction_Rover);
  if (std::abs(denominator) < 1e-12) return std::nullopt;
  const double t = R.col(2).dot(p0 - ray.origin_Rover) / denominator;
  if (t <= 0) return std::nullopt;
  return PlaneHit{t, R.transpose() * (ray.origin_Rover + t * ray.direction_Rover - p0)};
}

// The pixels a box may cover: its twelve edges' images, 9 points each, with 2 px to spare
// (distortion bends an edge between the points); the whole image if only some points project
// (the box reaches behind the camera or out of the lens's field), none if none do.
PixelRect BoxFootprint(const CameraModel& camera, const SolidBox& box) {
  double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
  int projected = 0, points = 0;
  for (int axis = 0; axis < 3; ++axis) {
    for (int edge = 0; edge < 4; ++edge) {
      Eigen::Vector3d p_Box = box.half_extent;
      p_Box[(axis + 1) % 3] *= edge & 1 ? 1 : -1;
      p_Box[(axis + 2) % 3] *= edge & 2 ? 1 : -1;
      for (int k = 0; k <= 8; ++k) {
        p_Box[axis] = box.half_extent[axis] * (k / 4.0 - 1);
        ++points;
        const Eigen::Vector3d p_Rover = box.X_RoverBox * p_Box;
        if ((p_Rover - camera.c).dot(camera.a) <= 0) continue;
        const auto uv = ProjectToPixel(camera, p_Rover);
        if (!uv.ok()) continue;
        ++projected;
        umin = std::min(umin, uv.value().x());
        umax = std::max(umax, uv.value().x());
        vmin = std::min(vmin, uv.value().y());
        vmax = std::max(vmax, uv.value().y());
      }
    }
  }
  if (projected == 0) return {};
  if (projected < points) return {0, 0, camera.width - 1, camera.height - 1};
  return RectAround(umin, umax, vmin, vmax, camera.width, camera.height);
}

// Draws the solid boxes in two passes: over the ground before the plate is drawn over them, and
// again after it where they are in front of it. In each, one ray through each pixel centre labels
// it with the face it meets first (or none); a pixel whose label differs from a neighbour's is
// resolved by kLinkSamples rays on a Fibonacci lattice (an edge at any angle to 1/21 px).
constexpr int kLinkSamples = 21;
constexpr int kLinkGenerator = 13;

class LinkPainter {
 public:
  LinkPainter(const CameraModel& camera, const RenderOptions& o,
              const Eigen::Isometry3d& X_RoverPlate)
      : X_RoverPlate_(X_RoverPlate), half_(0.5 * o.plate_side) {
    // Each face's radiance: flat faces, lit by the sun at their incidence (the links do not
    // shadow each other) or by a fixed light from above, ahead and to the right.
    const Eigen::Vector3d light =
        o.sun ? o.sun->to_sun_Rover.normalized() : Eigen::Vector3d(0.5, 0.3, -1).normalized();
    const double ambient = o.sun ? o.sun->ambient : 0.35;
    for (const SolidBox& box : o.links_Rover) {
      Link link{box.X_RoverBox.inverse(), box.half_extent, BoxFootprint(camera, box), {}};
      for (int face = 0; face < 6; ++face) {
        const Eigen::Vector3d n = (face & 1 ? 1.0 : -1.0) * box.X_RoverBox.linear().col(face / 2);
        link.radiance[size_t(face)] =
            o.link_albedo * (ambient + (1 - ambient) * std::max(0.0, n.dot(light)));
      }
      if (link.rect.Empty()) continue;
      rect_ = rect_.Empty()
                  ? link.rect
                  : PixelRect{std::min(rect_.u0, link.rect.u0), std::min(rect_.v0, link.rect.v0),
                              std::max(rect_.u1, link.rect.u1), std::max(rect_.v1, link.rect.v1)};
      links_.push_back(link);
    }
    if (!rect_.Empty()) {
      rays_.emplace(camera, rect_.u0 - 0.5, rect_.v0 - 0.5, rect_.u1 + 0.5, rect_.v1 + 0.5);
    }
  }

  // Draws the boxes over the ground, the plate ignored (it is drawn over them next).
  void PaintOverGround(cv::Mat* radiance) const { Paint(rect_, nullptr, radiance); }

  // Then draws them again where they are in front of the plate: plate_rect holds the pixels the
  // plate may cover and coverage its share of each, which loses the share hidden. Returns the
  // plate area hidden (px).
  double PaintOverPlate(const PixelRect& plate_rect, cv::Mat* coverage, cv::Mat* radiance) const {
    const PixelRect both{std::max(rect_.u0, plate_rect.u0), std::max(rect_.v0, plate_rect.v0),
                         std::min(rect_.u1, plate_rect.u1), std::min(rect_.v1, plate_rect.v1)};
    const PlateCover plate{plate_rect, coverage};
    return Paint(both, &plate, radiance);
  }

 private:
  struct PlateCover {
    PixelRect rect;
    cv::Mat* coverage;
  };
  struct Link {
    Eigen::Isometry3d X_BoxRover;
    Eigen::Vector3d half;
    PixelRect rect;
    std::array<double, 6> radiance;
  };

  // Over the plate when `plate` is given, else over the ground.
  double Paint(const PixelRect& rect, const PlateCover* plate, cv::Mat* radiance) const {
    if (rect.Empty() || links_.empty()) return 0;
    const bool over_plate = plate != nullptr;
    const int cw = rect.u1 - rect.u0 + 1, ch = rect.v1 - rect.v0 + 1;
    std::vector<int> label(size_t(cw) * size_t(ch), -1);
    for (int v = rect.v0; v <= rect.v1; ++v) {
      for (int u = rect.u0; u <= rect.u1; ++u) {
        label[size_t(v - rect.v0) * size_t(cw) + size_t(u - rect.u0)] =
            Nearest(u, v, u, v, over_plate);
      }
    }
    auto label_at = [&](int u, int v) {
      return rect.Contains(u, v) ? label[size_t(v - rect.v0) * size_t(cw) + size_t(u - rect.u0)]
                                 : -1;
    };
    double hidden_area = 0;
    for (int v = rect.v0; v <= rect.v1; ++v) {
      float* row = radiance->ptr<float>(v);
      for (int u = rect.u0; u <= rect.u1; ++u) {
        const int l = label_at(u, v);
        const bool edge = l != label_at(u - 1, v) || l != label_at(u + 1, v) ||
                          l != label_at(u, v - 1) || l != label_at(u, v + 1);
        if (!edge && l < 0) continue;
        double share = 1, link_radiance = Radiance(l);
        if (edge) {
          int on_link = 0;
          double sum = 0;
          for (int k = 0; k < kLinkSamples; ++k) {
            const double a = (k + 0.5) / kLinkSamples;
            const double b = std::fmod((k * kLinkGenerator + 0.5) / kLinkSamples, 1.0);
            const int f = Nearest(u - 0.5 + a, v - 0.5 + b, u, v, over_plate);
            if (f < 0) continue;
            ++on_link;
            sum += Radiance(f);
          }
          if (on_link == 0) continue;
          share = double(on_link) / kLinkSamples;
          link_radiance = sum / on_link;
        }
        row[u] = static_cast<float>((1 - share) * row[u] + share * link_radiance);
        if (plate) {
          float& cover = plate->coverage->at<float>(v - plate->rect.v0, u - plate->rect.u0);
          const float hidden = std::min(cover, static_cast<float>(share));
          hidden_area += hidden;
          cover -= hidden;
        }
      }
    }
    return hidden_area;
  }

  double Radiance(int label) const {
    return label < 0 ? 0.0 : links_[size_t(label / 6)].radiance[size_t(label % 6)];
  }

  // The face (link * 6 + face) the ray through (x, y), in pixel (u, v), meets first; -1 if none.
  // over_plate: -1 too unless the ray meets the plate behind that face.
  int Nearest(double x, double y, int u, int v, bool over_plate) const {
    Ray ray;
    if (!rays_->At(x, y, &ray)) return -1;
    int nearest = -1;
    double t_nearest = std::numeric_limits<double>::infinity();
    for (size_t k = 0; k < links_.size(); ++k) {
      const Link& link = links_[k];
      if (!link.rect.Contains(u, v)) continue;
      const Eigen::Vector3d o = link.X_BoxRover * ray.origin_Rover;
      const Eigen::Vector3d d = link.X_BoxRover.linear() * ray.direction_Rover;
      double t = 0;
      int axis = -1;
      if (!EntersBox(o, d, link.half, &t, &axis) || axis < 0 || t >= t_nearest) continue;
      t_nearest = t;
      nearest =
          int(k) * 6 + 2 * axis + (d[axis] < 0 ? 1 : 0);  // entered through the face facing -d
    }
    if (nearest < 0 || !over_plate) return nearest;
    const std::optional<PlaneHit> hit = MeetPlatePlane(X_RoverPlate_, ray);
    if (!hit || hit->t <= t_nearest) return -1;
    return std::abs(hit->p_Plate.x()) <= half_ && std::abs(hit->p_Plate.y()) <= half_ ? nearest
                                                                                      : -1;
  }

  Eigen::Isometry3d X_RoverPlate_;
  double half_;
  std::vector<Link> links_;
  PixelRect rect_;
  std::optional<RayGrid> rays_;
};

}  // namespace

double SunShare(const Sun& sun, const Eigen::Vector3d& p_Rover) {
  return SunShadows(sun).Share(p_Rover);
}

double ShadedShare(const Sun& sun, const Eigen::Isometry3d& X_RoverPlate, double side) {
  const SunShadows shadows(sun);
  constexpr int kGrid = 12;
  int shaded = 0;
  for (int a = 0; a < kGrid; ++a) {
    for (int b = 0; b < kGrid; ++b) {
      const Eigen::Vector3d p_Plate(side * ((a + 0.5) / kGrid - 0.5),
                                    side * ((b + 0.5) / kGrid - 0.5), 0);
      shaded += shadows.Share(X_RoverPlate * p_Plate) < 0.5;
    }
  }
  return double(shaded) / (kGrid * kGrid);
}

SolidBox BoxAlong(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double width,
                  double depth) {
  const Eigen::Vector3d along = p1 - p0;
  const Eigen::Vector3d x = along.normalized(), y = x.unitOrthogonal();
  SolidBox box;
  box.X_RoverBox.linear() << x, y, x.cross(y);
  box.X_RoverBox.translation() = 0.5 * (p0 + p1);
  box.half_extent = 0.5 * Eigen::Vector3d(along.norm(), width, depth);
  return box;
}

std::vector<SolidBox> ArmLinkBoxes(const DhChain& chain, const Eigen::VectorXd& q, double width,
                                   double depth) {
  const std::vector<Eigen::Vector3d> skeleton = chain.SkeletonPoints(q);
  std::vector<SolidBox> boxes;
  for (size_t i = 0; i + 2 < skeleton.size(); ++i) {
    if ((skeleton[i + 1] - skeleton[i]).norm() < 0.01) continue;
    boxes.push_back(BoxAlong(skeleton[i], skeleton[i + 1], width, depth));
  }
  return boxes;
}

StatusOr<Rendering> RenderFiducial(const CameraModel& camera, const Eigen::Isometry3d& X_RoverPlate,
                                   const RenderOptions& o) {
  VGM_RETURN_IF_ERROR(CheckOptions(o));
  const int w = camera.width, h = camera.height;
  if (w <= 0 || h <= 0) return InvalidInput("the camera model has no image dimensions");
  cv::RNG rng(o.seed);
  cv::Mat radiance(h, w, CV_32F);
  PaintTerrain(o, rng, &radiance);
  PaintRocks(o, rng, &radiance);
  const LinkPainter links(camera, o, X_RoverPlate);
  links.PaintOverGround(&radiance);

  Rendering out;
  const Eigen::Vector3d p0 = X_RoverPlate.translation();
  const Eigen::Matrix3d R = X_RoverPlate.linear();
  const Eigen::Vector3d n = R.col(2);
  if (auto uv = ProjectToPixel(camera, p0); uv.ok()) out.uv_centre = uv.value();
  out.facing = n.dot(camera.c - p0) > 0;
  const PlateLight plate_light(o, X_RoverPlate, out.facing);

  // The plate's footprint: its outline, densely sampled because distortion bends it.
  double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
  const double half = 0.5 * o.plate_side;
  constexpr int kOutline = 32;
  for (int side = 0; side < 4; ++side) {
    for (int i = 0; i <= kOutline; ++i) {
      const double t = -half + o.plate_side * i / kOutline;
      const double x = side == 0 ? t : side == 1 ? half : side == 2 ? -t : -half;
      const double y = side == 0 ? -half : side == 1 ? t : side == 2 ? half : -t;
      const auto uv = ProjectToPixel(camera, p0 + R.col(0) * x + R.col(1) * y);
      if (!uv.ok()) continue;
      umin = std::min(umin, uv.value().x());
      umax = std::max(umax, uv.value().x());
      vmin = std::min(vmin, uv.value().y());
      vmax = std::max(vmax, uv.value().y());
    }
  }
  // Pixels [u0, u1] x [v0, v1] may hold part of the plate (none if no outline point projects).
  const PixelRect plate_rect =
      umin <= umax ? RectAround(umin, umax, vmin, vmax, w, h) : PixelRect{};
  const int u0 = plate_rect.u0, u1 = plate_rect.u1, v0 = plate_rect.v0, v1 = plate_rect.v1;
  // Plate coverage of the pixels [u0, u1] x [v0, v1] (only there can it be non-zero).
  cv::Mat coverage(std::max(0, v1 - v0 + 1), std::max(0, u1 - u0 + 1), CV_32F, cv::Scalar(0));
  if (u0 <= u1 && v0 <= v1) {
    const int cw = u1 - u0 + 2, ch = v1 - v0 + 2;  // pixel corners
    std::vector<Corner> corners(size_t(cw) * ch);
    for (int j = 0; j < ch; ++j) {
      for (int i = 0; i < cw; ++i) {
        const auto ray = PixelToRay(camera, Eigen::Vector2d(u0 - 0.5 + i, v0 - 0.5 + j));
        if (!ray.ok()) continue;
        const std::optional<PlaneHit> hit = MeetPlatePlane(X_RoverPlate, ray.value());
        if (!hit) continue;
        const Eigen::Vector3d& p_Plate = hit->p_Plate;
        corners[size_t(j) * cw + i] = {true, p_Plate.x(), p_Plate.y(),
                                       plate_light.At(p_Plate.x(), p_Plate.y())};
      }
    }
    for (int v = v0; v <= v1; ++v) {
      float* row = radiance.ptr<float>(v);
      float* cover_row = coverage.ptr<float>(v - v0) - u0;
      for (int u = u0; u <= u1; ++u) {
        const size_t k = size_t(v - v0) * cw + (u - u0);
        const Corner& c00 = corners[k];
        const Corner& c10 = corners[k + 1];
        const Corner& c01 = corners[k + cw];
        const Corner& c11 = corners[k + cw + 1];
        if (!(c00.valid && c10.valid && c01.valid && c11.valid)) continue;  // plate edge-on
        const int l = c00.spot.label;
        const bool uniform =
            (l & 16) == 0 && l == c10.spot.label && l == c01.spot.label && l == c11.spot.label;
        const double cx = 0.25 * (c00.x + c10.x + c01.x + c11.x);
        const double cy = 0.25 * (c00.y + c10.y + c01.y + c11.y);
        if (uniform && l != 0) {
          row[u] = static_cast<float>(plate_light.Radiance(c00.spot, cx, cy));
          cover_row[u] = 1;
          continue;
        }
        if (uniform) {
          // All four corners off the plate: only a plate corner poking in can change the pixel.
          const double xmin = std::min({c00.x, c10.x, c01.x, c11.x});
          const double xmax = std::max({c00.x, c10.x, c01.x, c11.x});
          const double ymin = std::min({c00.y, c10.y, c01.y, c11.y});
          const double ymax = std::max({c00.y, c10.y, c01.y, c11.y});
          if (xmax <= -half || xmin >= half || ymax <= -half || ymin >= half) continue;
        }
        double sum = 0;
        int on_plate = 0;
        for (int s = 0; s < kSamples; ++s) {
          const double a = (s + 0.5) / kSamples;
          const double b = std::fmod((s * kGenerator + 0.5) / kSamples, 1.0);
          const double x =
              (1 - a) * (1 - b) * c00.x + a * (1 - b) * c10.x + (1 - a) * b * c01.x + a * b * c11.x;
          const double y =
              (1 - a) * (1 - b) * c00.y + a * (1 - b) * c10.y + (1 - a) * b * c01.y + a * b * c11.y;
          const Spot spot = plate_light.At(x, y);
          if (spot.label == 0) continue;
          sum += plate_light.Radiance(spot, cx, cy);
          ++on_plate;
        }
        const double f = double(on_plate) / kSamples;
        row[u] = static_cast<float>(sum / kSamples + (1 - f) * row[u]);
        cover_row[u] = static_cast<float>(f);
      }
    }
  }
  out.plate_area_px = coverage.empty() ? 0.0 : cv::sum(coverage)[0];

  // Occlusion: a half-plane in the image, placed so that it hides the asked fraction of the
  // plate's area (by the area-weighted quantile of the plate's pixels along its normal), placed
  // before the links hide any of the plate and drawn over them.
  const Eigen::Vector2d m(std::cos(o.occlusion_angle), std::sin(o.occlusion_angle));
  double offset = 0;
  const bool occluder = o.occlusion_fraction > 0 && out.plate_area_px > 0;
  if (occluder) {
    std::vector<std::pair<double, double>> along;  // (m . p, coverage)
    for (int v = v0; v <= v1; ++v) {
      for (int u = u0; u <= u1; ++u) {
        const float c = coverage.at<float>(v - v0, u - u0);
        if (c > 0) along.emplace_back(m.x() * u + m.y() * v, c);
      }
    }
    std::sort(along.begin(), along.end());
    double hidden = 0;
    offset = along.back().first + 1;
    for (auto it = along.rbegin(); it != along.rend(); ++it) {
      hidden += it->second;
      offset = it->first;
      if (hidden >= o.occlusion_fraction * out.plate_area_px) break;
    }
    offset -= 0.5;  // the quantile pixel is wholly hidden
  }

  const double links_hidden_area = links.PaintOverPlate(plate_rect, &coverage, &radiance);
  double hidden_area = 0;
  if (occluder) {
    for (int v = 0; v < h; ++v) {
      float* row = radiance.ptr<float>(v);
      for (int u = 0; u < w; ++u) {
        const double c = std::clamp(m.x() * u + m.y() * v - offset + 0.5, 0.0, 1.0);
        if (c <= 0) continue;
        row[u] = static_cast<float>((1 - c) * row[u] + c * o.occlusion_albedo);
        if (u >= u0 && u <= u1 && v >= v0 && v <= v1) {
          hidden_area += c * coverage.at<float>(v - v0, u - u0);
        }
      }
    }
  }
  if (out.plate_area_px > 0) {
    out.occluded_fraction = hidden_area / out.plate_area_px;
    out.links_hidden_fraction = links_hidden_area / out.plate_area_px;
  }

  if (o.blur_sigma_px > 0.05) cv::GaussianBlur(radiance, radiance, cv::Size(0, 0), o.blur_sigma_px);

  // Exposure, shot and read noise, saturation and quantisation, as the sensor does them.
  cv::Mat noise(1, w, CV_32F);  // one row at a time: no second full-size buffer
  // A 12-bit sensor's samples go into a 16-bit PNG scaled to its full range (PNG's rule for
  // sBIT): levels k * 65535 / 4095.
  out.image = GrayImage(w, h, o.bit_depth == 8 ? 8 : 16);
  if (o.bit_depth == 12) out.image.significant_bits = 12;
  const double levels = 1.0 / out.image.QuantumStep();
  const double scale = out.image.FullScale() / levels;
  const double read2 = o.read_noise * o.read_noise, shot2 = o.shot_noise * o.shot_noise;
  for (int v = 0; v < h; ++v) {
    const float* row = radiance.ptr<float>(v);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
    const float* z = noise.ptr<float>(0);
    uint16_t* dst = &out.image.pixels[size_t(v) * w];
    for (int u = 0; u < w; ++u) {
      const double signal = o.exposure * row[u];
      const double value = signal + std::sqrt(read2 + shot2 * std::max(signal, 0.0)) * z[u];
      dst[u] = static_cast<uint16_t>(
          std::round(std::round(std::clamp(value, 0.0, 1.0) * levels) * scale));
    }
  }
  return out;
}

RenderOptions RandomConditions(std::mt19937_64& rng, const ConditionRanges& ranges) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto uniform = [&](double a, double b) { return a + (b - a) * unit(rng); };
  RenderOptions o;
  o.seed = rng();
  o.exposure = uniform(0.35, 1.0);
  const double g = uniform(0.0, 12.0), ga = uniform(0.0, 2 * M_PI);  // up to +-24 % over the plate
  o.gradient_per_m = g * Eigen::Vector2d(std::cos(ga), std::sin(ga));
  o.blur_sigma_px = uniform(0.4, 1.5);
  o.read_noise = uniform(0.002, 0.012);
  o.shot_noise = uniform(0.005, 0.02);
  o.terrain_albedo = uniform(0.2, 0.4);
  o.terrain_contrast = uniform(0.05, 0.15);
  if (unit(rng) < ranges.shadow_probability) {
    o.shadow = true;
    const double a = uniform(0.0, 2 * M_PI);
    o.shadow_normal = Eigen::Vector2d(std::cos(a), std::sin(a));
    o.shadow_offset = uniform(-0.4, 0.4) * o.plate_side;
    o.shadow_factor = uniform(0.2, 0.5);
  }
  if (unit(rng) < ranges.occlusion_probability) {
    o.occlusion_fraction = uniform(0.05, ranges.max_occlusion);
    o.occlusion_angle = uniform(0.0, 2 * M_PI);
  }
  return o;
}

}  // namespace vgm
