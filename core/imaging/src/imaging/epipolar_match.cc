#include "vgm/imaging/epipolar_match.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <vector>

#include "vgm/camera/projection.h"

namespace vgm {
namespace {

// Bilinear interpolation, fraction of full scale; the caller keeps (u, v) inside the image.
double Sample(const GrayImage& image, double u, double v) {
  const int u0 = static_cast<int>(std::floor(u));
  const int v0 = static_cast<int>(std::floor(v));
  const double fu = u - u0;
  const double fv = v - v0;
  const int u1 = std::min(u0 + 1, image.width - 1);
  const int v1 = std::min(v0 + 1, image.height - 1);
  const double top = (1 - fu) * image.at(u0, v0) + fu * image.at(u1, v0);
  const double bottom = (1 - fu) * image.at(u0, v1) + fu * image.at(u1, v1);
  return ((1 - fv) * top + fv * bottom) / image.FullScale();
}

bool WindowInside(const GrayImage& image, const Eigen::Vector2d& uv, int h) {
  return uv.x() - h >= 0 && uv.y() - h >= 0 && uv.x() + h <= image.width - 1 &&
         uv.y() + h <= image.height - 1;
}

// The window around uv, zero-mean; false when it has no variance.
void Window(const GrayImage& image, const Eigen::Vector2d& uv, int h, std::vector<double>* values,
            double* sigma) {
  values->clear();
  double mean = 0;
  for (int dv = -h; dv <= h; ++dv) {
    for (int du = -h; du <= h; ++du) {
      values->push_back(Sample(image, uv.x() + du, uv.y() + dv));
      mean += values->back();
    }
  }
  mean /= static_cast<double>(values->size());
  double sum2 = 0;
  for (double& x : *values) {
    x -= mean;
    sum2 += x * x;
  }
  *sigma = std::sqrt(sum2 / static_cast<double>(values->size()));
}

std::string Score(double x) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.3f", x);
  return text;
}

}  // namespace

StatusOr<EpipolarMatch> MatchAlongEpipolar(const GrayImage& left, const GrayImage& right,
                                           const CameraModel& left_model,
                                           const CameraModel& right_model,
                                           const Eigen::Vector2d& uv_left,
                                           const EpipolarMatchOptions& options) {
  const int h = options.half_window_px;
  if (h < 1 || !(options.range_min_m > 0) || !(options.range_max_m > options.range_min_m)) {
    return InvalidInput("epipolar match: bad window or range");
  }
  if (!WindowInside(left, uv_left, h)) {
    return InvalidInput("left pixel (" + Score(uv_left.x()) + ", " + Score(uv_left.y()) +
                        ") is not in the left image with a " + std::to_string(2 * h + 1) +
                        " px window around it");
  }
  VGM_ASSIGN_OR_RETURN(const Ray ray, PixelToRay(left_model, uv_left));
  std::vector<double> reference, candidate;
  double reference_sigma = 0;
  Window(left, uv_left, h, &reference, &reference_sigma);
  if (reference_sigma < options.min_texture) {
    return NoSolution("no texture to correlate around the left pixel (window sigma " +
                      Score(reference_sigma) + " of full scale, below " +
                      Score(options.min_texture) + ")");
  }

  // Walk inverse range so that steps are roughly even in disparity, adapting the step to keep
  // consecutive curve points about half a pixel apart.
  struct CurvePoint {
    Eigen::Vector2d uv;
    double range_m;
    double score;
  };
  std::vector<CurvePoint> curve;
  const double s_near = 1.0 / options.range_min_m;
  const double s_far = 1.0 / options.range_max_m;
  double s = s_near;
  double ds = (s_near - s_far) / 1000.0;
  std::optional<Eigen::Vector2d> previous;
  constexpr int kMaxSamples = 100000;
  while (s >= s_far && static_cast<int>(curve.size()) < kMaxSamples) {
    const double range = 1.0 / s;
    const auto uv = ProjectToPixel(right_model, ray.origin_Rover + range * ray.direction_Rover);
    if (uv.ok() && previous) {
      const double step_px = (*uv - *previous).norm();
      if (step_px > 1e-6) ds *= std::clamp(0.5 / step_px, 0.5, 2.0);
    }
    if (uv.ok()) previous = *uv;
    if (uv.ok() && WindowInside(right, *uv, h)) {
      double sigma = 0;
      Window(right, *uv, h, &candidate, &sigma);
      double dot = 0;
      for (size_t i = 0; i < reference.size(); ++i) dot += reference[i] * candidate[i];
      const double score =
          sigma > 0 ? dot / (static_cast<double>(reference.size()) * reference_sigma * sigma) : -1;
      curve.push_back({*uv, range, score});
    }
    s -= ds;
  }
  if (curve.size() < 3) {
    return NoSolution(
        "the epipolar curve of the left pixel does not cross the right image "
        "within the working range");
  }
  size_t best = 0;
  for (size_t i = 1; i < curve.size(); ++i) {
    if (curve[i].score > curve[best].score) best = i;
  }
  double second = -1;
  for (size_t i = 1; i + 1 < curve.size(); ++i) {
    const bool peak = curve[i].score >= curve[i - 1].score && curve[i].score >= curve[i + 1].score;
    if (peak && (curve[i].uv - curve[best].uv).norm() > options.distinct_px) {
      second = std::max(second, curve[i].score);
    }
  }
  EpipolarMatch match;
  match.score = curve[best].score;
  match.second_score = second;
  match.samples = static_cast<int>(curve.size());
  if (match.score < options.min_score) {
    return NoSolution("no match: the best correlation along the epipolar curve is " +
                      Score(match.score) + ", below " + Score(options.min_score));
  }
  if (match.score - second < options.min_margin) {
    return NoSolution("ambiguous: two matches along the epipolar curve score " +
                      Score(match.score) + " and " + Score(second) + " (margin below " +
                      Score(options.min_margin) + ")");
  }
  // A parabola through the peak and its neighbours places it between curve points.
  match.uv_right = curve[best].uv;
  match.range_m = curve[best].range_m;
  if (best > 0 && best + 1 < curve.size()) {
    const double a = curve[best - 1].score, b = curve[best].score, c = curve[best + 1].score;
    const double denominator = a - 2 * b + c;
    if (denominator < 0) {
      const double t = std::clamp(0.5 * (a - c) / denominator, -0.5, 0.5);
      const CurvePoint& side = t < 0 ? curve[best - 1] : curve[best + 1];
      const double w = std::abs(t);
      match.uv_right = (1 - w) * curve[best].uv + w * side.uv;
      match.range_m = (1 - w) * curve[best].range_m + w * side.range_m;
    }
  }
  return match;
}

StatusOr<std::vector<Eigen::Vector2d>> EpipolarCurve(const CameraModel& left_model,
                                                     const CameraModel& right_model,
                                                     const Eigen::Vector2d& uv_left,
                                                     double range_min_m, double range_max_m,
                                                     int points) {
  if (!(range_min_m > 0) || !(range_max_m > range_min_m) || points < 2) {
    return InvalidInput("epipolar curve: bad range or point count");
  }
  VGM_ASSIGN_OR_RETURN(const Ray ray, PixelToRay(left_model, uv_left));
  std::vector<Eigen::Vector2d> curve;
  for (int i = 0; i < points; ++i) {
    const double s = 1 / range_min_m + (1 / range_max_m - 1 / range_min_m) * i / (points - 1);
    const auto uv = ProjectToPixel(right_model, ray.origin_Rover + ray.direction_Rover / s);
    if (uv.ok()) curve.push_back(*uv);
  }
  return curve;
}

}  // namespace vgm
