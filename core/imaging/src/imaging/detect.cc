#include "vgm/imaging/detect.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "vgm/common/statistics.h"
#include "vgm/imaging/blurred_saddle.h"
#include "vgm/io/text.h"

namespace vgm {
namespace {

// The acceptance tests. Each is a property of a checker saddle, not of a data set: the values
// leave a wide margin for tilt, blur, noise and shadows and none for a texture, an edge or a
// corner.
constexpr double kMinLineAngle = 20.0 * M_PI / 180;  // two distinct lines, even at 60 deg tilt
constexpr double kMinFlip = 0.8;        // a boundary line reverses its step at the centre...
constexpr double kMinSideRatio = 0.1;   // ...and continues on both sides of it
constexpr double kMinExplained = 0.35;  // the two lines hold a good share of the gradient energy
constexpr double kMinSnr = 10.0;  // contrast over noise: a strong detection, well above texture
constexpr double kMaxEdgeSigmaPx = 4.0;
// The plate is printed black on white (~14 : 1): in the same light its dark quadrants must be
// under a fifth of the bright ones, which allows a sensor black offset up to ~14 % of the white
// level. Terrain and rocks rarely reach 5 : 1 between neighbours in the same light.
constexpr double kMinPrintContrast = 5.0;
// How many standard errors below kMinPrintContrast the print's contrast may fall at a boundary
// line's end in the fit window (the light terms there are extrapolated from fewer pixels).
constexpr double kPrintSigmas = 3.0;
// Fraction of full-scale pixels in the fit window: clipped white squares (about half the window)
// are left out of the fit; with more, the black squares are clipped too.
constexpr double kMaxSaturated = 0.6;
constexpr double kMinVisible = 0.5;
constexpr double kMinExtentPx = 3.0;
constexpr double kSmoothSigmaPx = 1.0;  // pre-smoothing for the response and the gradients
constexpr int kMaxCandidates = 25;
// A fit has converged when its centre moves less than 1e-7 px in a step or its cost falls by less
// than this share: on a texture that only resembles a saddle the centre may creep for every
// iteration allowed, each paying for the exact blur near all three edges. (Measured in
// docs/imaging.md: the sweeps find the same plates as accurately, one of 2,400 less, and the
// detector takes 30 % less time.)
constexpr double kFunctionTolerance = 1e-7;
constexpr double kMaxModelRadiusPx = 15.0;
// The fit must leave only noise: residuals within 1.5 times the noise plus 2 % of the contrast for
// what the model simplifies (the exact blur of non-orthogonal lines, lens curvature).
constexpr double kMaxFitRmsOverNoise = 1.5;
constexpr double kModelError = 0.02;
// Pixels missed by more than 3 noise sigmas (plus the allowance): 0.3 % for pure noise; more
// than this share means an occluder or another object covers part of the fit window.
constexpr double kMaxOutliers = 0.05;
// A straight edge off the boundary lines with this share of the gradient energy near the centre
// is allowed for as a shadow (a false one fits a shade factor near 1 and changes nothing).
constexpr double kMinShadowEnergy = 0.03;
constexpr double kMaxShadowFactor = 0.9;  // a fitted shade dimmer than this is a shadow
// Each boundary line keeps this length clear of a shade's blurred edge: what measures its place.
constexpr double kMinClearLinePx = 3.0;
// A fit explains a window nearly as well as another when its robust rms is at most this many
// times the other's (with at most twice the share of pixels unexplained). At 1.0 (as well or
// better) a bright square wholly in shade, its edge over the dark squares, came back 0.09 px
// off (DetectFiducial.FindsAPlateWithADarkSquareWhollyInShade); docs/imaging.md, step 7.
constexpr double kNearlyAsWellRms = 1.1;
// Beyond this many blur sigmas from one of the three edges of a shaded print its closed forms
// hold to 2 Phi(-4) = 6e-5 of the print's range; nearer all three the exact form is used.
constexpr double kExactReach = 4.0;
// The pixels must fix the centre to this standard error (px): a small or foreshortened window,
// or an edge that can take up a line's place, leaves a centre the fit cannot vouch for.
constexpr double kMaxCentreSigmaPx = 0.05;

// ChESS ring of radius 5.
constexpr std::array<std::array<int, 2>, 16> kRing = {{{5, 0},
                                                       {5, 2},
                                                       {4, 4},
                                                       {2, 5},
                                                       {0, 5},
                                                       {-2, 5},
                                                       {-4, 4},
                                                       {-5, 2},
                                                       {-5, 0},
                                                       {-5, -2},
                                                       {-4, -4},
                                                       {-2, -5},
                                                       {0, -5},
                                                       {2, -5},
                                                       {4, -4},
                                                       {5, -2}}};

// The analysed part of the image: the raw pixels scaled to [0, 1] and a smoothed float copy;
// (u, v) are image coordinates, (u - u0, v - v0) the smoothed matrix's column and row. Nothing
// else is allocated at image size: fresh pages cost more than the arithmetic here.
struct Region {
  const GrayImage* image = nullptr;
  float scale = 1;
  cv::Mat smooth;
  int u0 = 0, v0 = 0;
  bool Inside(double u, double v, double margin) const {
    return u - u0 >= margin && v - v0 >= margin && u - u0 <= smooth.cols - 1 - margin &&
           v - v0 <= smooth.rows - 1 - margin;
  }
  float Raw(int u, int v) const { return image->at(u, v) * scale; }
  float Smooth(int u, int v) const { return smooth.at<float>(v - v0, u - u0); }
  Eigen::Vector2d Gradient(int u, int v) const {
    return {0.5 * (Smooth(u + 1, v) - Smooth(u - 1, v)),
            0.5 * (Smooth(u, v + 1) - Smooth(u, v - 1))};
  }
  // The gradient's direction modulo pi, computed once per pixel when first asked for (in 32 x 32
  // tiles allocated on first use).
  double Angle(int u, int v) const {
    const int x = u - u0, y = v - v0;
    const int tiles_x = (smooth.cols + 31) / 32;
    const size_t tile = size_t(y / 32) * tiles_x + size_t(x / 32);
    if (angle_tiles.empty()) angle_tiles.resize(size_t((smooth.rows + 31) / 32) * tiles_x);
    auto& block = angle_tiles[tile];
    if (block.empty()) block.assign(32 * 32, std::nanf(""));
    float& cached = block[size_t(y % 32) * 32 + size_t(x % 32)];
    if (std::isnan(cached)) {
      const Eigen::Vector2d g = Gradient(u, v);
      double angle = std::atan2(g.y(), g.x());
      if (angle < 0) angle += M_PI;
      if (angle >= M_PI) angle -= M_PI;
      cached = static_cast<float>(angle);
    }
    return cached;
  }
  mutable std::vector<std::vector<float>> angle_tiles;
  // Bilinear gradient at a sub-pixel position (Inside(u, v, 2) must hold).
  Eigen::Vector2d GradientAt(double u, double v) const {
    const int iu = int(std::floor(u)), iv = int(std::floor(v));
    const double a = u - iu, b = v - iv;
    return (1 - a) * (1 - b) * Gradient(iu, iv) + a * (1 - b) * Gradient(iu + 1, iv) +
           (1 - a) * b * Gradient(iu, iv + 1) + a * b * Gradient(iu + 1, iv + 1);
  }
};

struct Pixel {
  Eigen::Vector2d p;  // image position
  Eigen::Vector2d g;  // gradient of the smoothed image
  double weight;      // |g|^2 times the window
  double angle;       // gradient direction modulo pi
};

struct Line {
  Eigen::Vector2d n, d;  // unit normal and direction
  double rho = 0;        // n . p = rho
  int sign = 1;          // sign of (g . n) * (d . (p - c)) along the line
  double flip = 0, rms = 0;
};

struct Fit {
  Eigen::Vector2d c;
  Line lines[2];
  double explained = 0, angle = 0;
  double tolerance = 0;  // of a pixel's gradient direction from a line's normal
  // A third straight edge near the centre (a shadow edge), found by FindShadowEdge.
  std::optional<Line> shadow;
};

double AngleDistance(double a, double b) {  // between directions modulo pi
  const double d = std::fmod(std::abs(a - b), M_PI);
  return std::min(d, M_PI - d);
}

// Whether a gradient pixel belongs to one of the fit's boundary lines: their orientation, near
// them, and the step's sign on its side of the centre.
bool OnBoundaryLine(const Fit& fit, const Pixel& pixel) {
  for (const Line& line : fit.lines) {
    if (AngleDistance(pixel.angle, std::atan2(line.n.y(), line.n.x())) > fit.tolerance) continue;
    const double t = line.d.dot(pixel.p - fit.c);
    const bool sign_ok =
        std::abs(t) <= 1.0 || (((pixel.g.dot(line.n) > 0) == (t > 0)) == (line.sign > 0));
    if (sign_ok && std::abs(line.n.dot(pixel.p) - line.rho) <= 3 * line.rms + 0.5) return true;
  }
  return false;
}

// Robust weighted total least squares for one boundary line through the class's pixels.
Line FitLine(const std::vector<const Pixel*>& pixels, const Eigen::Vector2d& c) {
  std::vector<double> w(pixels.size());
  for (size_t i = 0; i < pixels.size(); ++i) w[i] = pixels[i]->weight;
  Line line;
  for (int round = 0; round < 4; ++round) {
    double sum = 0;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (size_t i = 0; i < pixels.size(); ++i) {
      sum += w[i];
      mean += w[i] * pixels[i]->p;
    }
    if (!(sum > 0)) return line;
    mean /= sum;
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (size_t i = 0; i < pixels.size(); ++i) {
      const Eigen::Vector2d e = pixels[i]->p - mean;
      cov += w[i] * e * e.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(cov);
    line.d = eigen.eigenvectors().col(1);
    line.n = Eigen::Vector2d(-line.d.y(), line.d.x());
    line.rho = line.n.dot(mean);
    // The step's sign on each side of the centre; pixels of the other sign are another edge.
    double agree = 0, total = 0, r2 = 0;
    std::vector<int> side(pixels.size());
    double signed_sum = 0;
    for (size_t i = 0; i < pixels.size(); ++i) {
      const double t = line.d.dot(pixels[i]->p - c);
      side[i] = std::abs(t) > 1.0 ? (((pixels[i]->g.dot(line.n) > 0) == (t > 0)) ? 1 : -1) : 0;
      signed_sum += pixels[i]->weight * side[i];
    }
    line.sign = signed_sum >= 0 ? 1 : -1;
    for (size_t i = 0; i < pixels.size(); ++i) {
      const double wi = pixels[i]->weight;
      const double r = line.n.dot(pixels[i]->p) - line.rho;
      if (side[i] != 0) {
        total += wi;
        if (side[i] == line.sign) agree += wi;
      }
      r2 += w[i] * r * r;
    }
    line.flip = total > 0 ? agree / total : 0;
    line.rms = std::sqrt(r2 / sum);
    for (size_t i = 0; i < pixels.size(); ++i) {
      const double r = line.n.dot(pixels[i]->p) - line.rho;
      const bool inlier = side[i] != -line.sign && std::abs(r) <= 3 * line.rms + 0.5;
      w[i] = inlier ? pixels[i]->weight : 0;
    }
  }
  return line;
}

// Fits the two boundary lines in the disk of radius w around c.
std::optional<Fit> FitLines(const Region& region, const Eigen::Vector2d& c, double w,
                            std::string* why) {
  if (!region.Inside(c.x(), c.y(), w + 2)) {
    *why = "too close to the image border";
    return std::nullopt;
  }
  std::vector<Pixel> pixels;
  constexpr int kBins = 180;
  std::array<double, kBins> histogram{};
  double total = 0;
  for (int v = int(std::ceil(c.y() - w)); v <= int(std::floor(c.y() + w)); ++v) {
    for (int u = int(std::ceil(c.x() - w)); u <= int(std::floor(c.x() + w)); ++u) {
      const Eigen::Vector2d p(u, v);
      const double r2 = (p - c).squaredNorm() / (w * w);
      if (r2 >= 1) continue;
      const Eigen::Vector2d g = region.Gradient(u, v);
      const double weight = g.squaredNorm() * (1 - r2) * (1 - r2);
      if (!(weight > 0)) continue;
      const double angle = region.Angle(u, v);
      pixels.push_back({p, g, weight, angle});
      histogram[std::min(kBins - 1, int(angle / M_PI * kBins))] += weight;
      total += weight;
    }
  }
  if (!(total > 0)) {
    *why = "no gradient";
    return std::nullopt;
  }
  std::array<double, kBins> smooth{};
  for (int b = 0; b < kBins; ++b) {
    for (int k = -4; k <= 4; ++k)
      smooth[b] += (5 - std::abs(k)) * histogram[(b + k + kBins) % kBins];
  }
  // The orientation peaks, strongest first, at least kMinLineAngle apart.
  std::vector<int> peaks;
  while (peaks.size() < 3) {
    int best = -1;
    for (int i = 0; i < kBins; ++i) {
      bool apart = true;
      for (int p : peaks) {
        const int d = std::min(std::abs(i - p), kBins - std::abs(i - p));
        apart = apart && d * M_PI / kBins >= kMinLineAngle;
      }
      if (apart && (best < 0 || smooth[i] > smooth[best])) best = i;
    }
    if (best < 0 || !(smooth[best] > 0)) break;
    peaks.push_back(best);
  }
  if (peaks.size() < 2) {
    *why = "fewer than two edge directions";
    return std::nullopt;
  }
  // The two strongest directions are the boundary lines unless one of them does not reverse its
  // step at the centre (a shadow edge across the plate can be as strong as a boundary line):
  // then the pair with the third direction whose weaker line reverses best.
  auto fit_pair = [&](int peak1, int peak2) -> std::optional<Fit> {
    const double a1 = (peak1 + 0.5) * M_PI / kBins, a2 = (peak2 + 0.5) * M_PI / kBins;
    const double tolerance = std::min(15.0 * M_PI / 180, 0.5 * AngleDistance(a1, a2));
    // Soft class membership (a smooth taper in angle) and a smooth hole at the centre, where the
    // two edges mix: hard masks would alias on the pixel grid around a sub-pixel centre.
    std::vector<Pixel> members[2];
    for (const Pixel& pixel : pixels) {
      const double hole = (pixel.p - c).squaredNorm() / ((pixel.p - c).squaredNorm() + 4.0);
      for (int k = 0; k < 2; ++k) {
        const double x = AngleDistance(pixel.angle, k == 0 ? a1 : a2) / tolerance;
        if (x >= 1) continue;
        Pixel member = pixel;
        member.weight *= (1 - x * x) * (1 - x * x) * hole;
        members[k].push_back(member);
      }
    }
    Fit fit;
    fit.tolerance = tolerance;
    for (int k = 0; k < 2; ++k) {
      if (members[k].size() < 4) return std::nullopt;
      std::vector<const Pixel*> pointers;
      for (const Pixel& member : members[k]) pointers.push_back(&member);
      fit.lines[k] = FitLine(pointers, c);
    }
    return fit;
  };
  auto min_flip = [](const std::optional<Fit>& f) {
    return f ? std::min(f->lines[0].flip, f->lines[1].flip) : -1.0;
  };
  std::optional<Fit> chosen = fit_pair(peaks[0], peaks[1]);
  if (peaks.size() == 3 && min_flip(chosen) < kMinFlip) {
    for (auto [p1, p2] : {std::pair{peaks[0], peaks[2]}, std::pair{peaks[1], peaks[2]}}) {
      std::optional<Fit> other = fit_pair(p1, p2);
      if (min_flip(other) > min_flip(chosen)) chosen = std::move(other);
    }
  }
  if (!chosen) {
    *why = "fewer than two edge directions";
    return std::nullopt;
  }
  Fit& fit = *chosen;
  Eigen::Matrix2d normals;
  normals.row(0) = fit.lines[0].n.transpose();
  normals.row(1) = fit.lines[1].n.transpose();
  fit.angle = std::acos(std::min(1.0, std::abs(fit.lines[0].d.dot(fit.lines[1].d))));
  if (fit.angle < kMinLineAngle) {
    *why = "the two edges are nearly parallel";
    return std::nullopt;
  }
  fit.c = normals.inverse() * Eigen::Vector2d(fit.lines[0].rho, fit.lines[1].rho);
  // What the two lines explain: pixels of their orientation, near them and of their sign.
  double explained = 0;
  for (const Pixel& pixel : pixels) {
    if (OnBoundaryLine(fit, pixel)) explained += pixel.weight;
  }
  fit.explained = explained / total;
  return chosen;
}

// Iterates the line fit to a fixed point. *not_a_saddle tells a refusal of the shape (an edge
// that does not reverse) from lines not found.
std::optional<Fit> Refine(const Region& region, Eigen::Vector2d c, double w, std::string* why,
                          bool* not_a_saddle) {
  std::optional<Fit> fit;
  // The model fit gives the final centre: the lines need only converge to 1e-3 px.
  for (int iteration = 0; iteration < 15; ++iteration) {
    fit = FitLines(region, c, w, why);
    if (!fit) return std::nullopt;
    if (iteration == 0 && std::min(fit->lines[0].flip, fit->lines[1].flip) < 0.6) {
      *why = "an edge does not reverse at the centre: a corner or an edge, not a saddle";
      *not_a_saddle = true;
      return std::nullopt;  // an early look saves the iterations on texture
    }
    const double step = (fit->c - c).norm();
    if (step > w) {
      *why = "the edge fit does not converge on a point";
      return std::nullopt;
    }
    c = fit->c;
    if (step < 1e-3) break;
  }
  return fit;
}

// Whether p lies in the model fit's window: the parallelogram |n_k . (p - c)| <= half_width[k].
bool InWindow(const Fit& fit, const double half_width[2], const Eigen::Vector2d& p) {
  const Eigen::Vector2d d = p - fit.c;
  return std::abs(fit.lines[0].n.dot(d)) <= half_width[0] &&
         std::abs(fit.lines[1].n.dot(d)) <= half_width[1];
}

// The strongest straight edge in the model fit's window that the boundary lines do not explain,
// if it holds a share of the gradient energy there: a shadow across the plate (or the edge of
// something else). The whole window, since a shade over its corners alone misleads the fit too.
std::optional<Line> FindShadowEdge(const Region& region, const Fit& fit, const double half_width[2],
                                   double sigma) {
  constexpr int kBins = 180;
  std::vector<Pixel> rest;
  std::array<double, kBins> histogram{};
  double total = 0;
  const double radius =
      std::hypot(half_width[0], half_width[1]) / std::max(std::sin(fit.angle), 0.2);
  for (int v = int(std::ceil(fit.c.y() - radius)); v <= int(std::floor(fit.c.y() + radius)); ++v) {
    for (int u = int(std::ceil(fit.c.x() - radius)); u <= int(std::floor(fit.c.x() + radius));
         ++u) {
      const Eigen::Vector2d p(u, v);
      if (!InWindow(fit, half_width, p) || !region.Inside(u, v, 2)) continue;
      const Eigen::Vector2d g = region.Gradient(u, v);
      const Pixel pixel{p, g, g.squaredNorm(), region.Angle(u, v)};
      total += pixel.weight;
      if (OnBoundaryLine(fit, pixel)) continue;
      rest.push_back(pixel);
      histogram[std::min(kBins - 1, int(pixel.angle / M_PI * kBins))] += pixel.weight;
    }
  }
  std::array<double, kBins> smooth{};
  for (int b = 0; b < kBins; ++b) {
    for (int k = -4; k <= 4; ++k)
      smooth[b] += (5 - std::abs(k)) * histogram[(b + k + kBins) % kBins];
  }
  const int peak = int(std::max_element(smooth.begin(), smooth.end()) - smooth.begin());
  const double a = (peak + 0.5) * M_PI / kBins;
  std::vector<const Pixel*> edge_pixels;
  double weight = 0;
  for (const Pixel& pixel : rest) {
    if (AngleDistance(pixel.angle, a) <= 10.0 * M_PI / 180) {
      edge_pixels.push_back(&pixel);
      weight += pixel.weight;
    }
  }
  if (edge_pixels.size() < 6 || !(weight >= kMinShadowEnergy * total)) return std::nullopt;
  Line edge = FitLine(edge_pixels, fit.c);
  // A step blurred by sigma (and the smoothing) spreads its squared gradient over about
  // 0.7 sigma either side; wider is not one straight edge but texture or the saddle's corners.
  if (!(edge.rms <= 0.7 * std::hypot(sigma, kSmoothSigmaPx) + 0.5)) return std::nullopt;
  double toward_light = 0;  // the gradient points to the lit side; n is to point into the shade
  for (const Pixel* pixel : edge_pixels) toward_light += pixel->weight * pixel->g.dot(edge.n);
  if (toward_light > 0) {
    edge.n = -edge.n;
    edge.rho = -edge.rho;
  }
  return edge;
}

// How far each boundary half-line keeps its step, from the centre: [line][0 = +d, 1 = -d].
struct Extents {
  double e[2][2] = {};
  double peak[2][2] = {};  // the step's gradient just off the centre, per half-line
};

Extents MeasureExtents(const Region& region, const Fit& fit, double limit) {
  Extents out;
  for (int k = 0; k < 2; ++k) {
    const Line& line = fit.lines[k];
    auto strength = [&](double s, int dir) {
      double best = -1e300;
      for (double o = -1.5; o <= 1.5; o += 0.5) {
        const Eigen::Vector2d q = fit.c + dir * s * line.d + o * line.n;
        if (!region.Inside(q.x(), q.y(), 2)) return -1e300;
        best = std::max(best, line.sign * dir * region.GradientAt(q.x(), q.y()).dot(line.n));
      }
      return best;
    };
    double peaks[2];
    for (int side = 0; side < 2; ++side) {
      const int dir = side == 0 ? 1 : -1;
      std::vector<double> near;
      for (double s = 2; s <= 4; s += 0.5) near.push_back(strength(s, dir));
      std::nth_element(near.begin(), near.begin() + near.size() / 2, near.end());
      peaks[side] = near[near.size() / 2];
      double extent = 2;
      int weak = 0;
      for (double s = 2; s <= limit; s += 0.5) {
        if (strength(s, dir) < 0.12 * peaks[side]) {
          if (++weak == 2) break;
        } else {
          weak = 0;
          extent = s;
        }
      }
      out.e[k][side] = peaks[side] > 0 ? extent : 0;
      out.peak[k][side] = std::max(0.0, peaks[side]);
    }
  }
  return out;
}

// The final estimate: the blurred checker fitted to the raw pixels by least squares, the
// maximum-likelihood centre under Gaussian noise. Near a saddle the unblurred scene is
//   L(p) [a0 + a . p + (b0 + b . p) sgn(d1) sgn(d2)],
// d_k = n_k . (p - c): light that varies linearly over the window (a, b), two boundary lines
// through c with normals at phi_1, phi_2, and L = 1, or, when a shadow edge crosses the window,
// 1 - (1 - f) H(d_s) with d_s = n_s . p - rho_s: one factor f for everything beyond a straight
// edge, so that the shade cannot take up a boundary line's reversal. The image is that scene
// blurred by a Gaussian of sigma s: S(d1 / s, d2 / s) (BlurSaddle) without a shade, and with one
// the shaded pattern blurred exactly (ShadedSaddleBlur), not the product of the blurred shade
// and the blurred print, which fails wherever the shade's edge comes near a boundary line. Only
// within 4 blur sigmas of all three edges, where no closed form holds, the exact one
// (ExactShadedSaddleBlur): no pixel near the centre is left out. The six light
// terms are solved linearly inside each Gauss-Newton step on (c, phi_1, phi_2, log s [, phi_s,
// rho_s, f]) (variable projection, Kaufman's Jacobian); pixels the model still cannot explain
// are down-weighted (Huber at 2.5 robust sigmas). Pixels at full scale are left out (clipped,
// they bound the light from below but do not measure it). A first fit places the shade's edge;
// the final one holds it there (or where the search for one put it).
class SaddleModelFit {
 public:
  enum class Shade {
    kNone,       // no shadow edge
    kProduct,    // the shade's edge free (locates it)
    kHeld,       // the edge held where the free fit or the search put it
    kAlongLine,  // the edge parallel to one boundary line, at a free offset from it
  };
  // Which line a kAlongLine shade runs along (0, 1) and on which side of it (+1: where
  // n_k . (p - c) + d > 0) the shade lies.
  struct AlongLine {
    int line;
    int side;
  };
  // How far from a shade's edge its blur (then the pixel's own width) still varies.
  static double BandHalfWidth(double sigma) { return 3.0 * sigma + 1.5; }
  // The window is the parallelogram |n_k . (p - c)| <= half_width[k] around the lines' crossing,
  // which follows the plate's own shape however foreshortened.
  SaddleModelFit(const Region& region, const Fit& fit, const double half_width[2], double sigma,
                 Shade shade, double shade_factor = 0.5, AlongLine along = {0, 1})
      : origin_(fit.c),
        shade_(fit.shadow || shade == Shade::kAlongLine ? shade : Shade::kNone),
        along_(along) {
    const Eigen::Vector2d& c = fit.c;
    const double sin_angle = std::max(std::sin(fit.angle), 0.2);
    const double reach = std::hypot(half_width[0], half_width[1]) / sin_angle;
    for (int v = int(std::ceil(c.y() - reach)); v <= int(std::floor(c.y() + reach)); ++v) {
      for (int u = int(std::ceil(c.x() - reach)); u <= int(std::floor(c.x() + reach)); ++u) {
        if (!InWindow(fit, half_width, Eigen::Vector2d(u, v)) || !region.Inside(u, v, 0)) continue;
        // A pixel at full scale says only that the light was at least that: it is left out
        // rather than fitted as if it had been measured.
        if (region.Raw(u, v) >= 1.0) continue;
        x_.push_back(u - c.x());
        y_.push_back(v - c.y());
        value_.push_back(region.Raw(u, v));
      }
    }
    weight_.assign(x_.size(), 1.0);
    theta_.resize(shade_ == Shade::kNone ? 5 : shade_ == Shade::kAlongLine ? 7 : 8);
    theta_.head<5>() << 0, 0, std::atan2(fit.lines[0].n.y(), fit.lines[0].n.x()),
        std::atan2(fit.lines[1].n.y(), fit.lines[1].n.x()), std::log(sigma);
    if (shade_ == Shade::kAlongLine) {
      theta_.tail<2>() << 0, shade_factor;  // (d px, f): the edge on the line to begin with
    } else if (shade_ != Shade::kNone) {
      const Line& edge = *fit.shadow;
      theta_.tail<3>() << std::atan2(edge.n.y(), edge.n.x()), edge.rho - edge.n.dot(c),
          shade_factor;
    }
  }

  // One evaluation: the weighted cost, the residuals and, if asked, their Jacobian.
  double Evaluate(const Eigen::VectorXd& theta, Eigen::VectorXd* r,
                  Eigen::MatrixXd* jacobian) const {
    const Eigen::Index n = Eigen::Index(x_.size());
    const Eigen::Index m = theta.size();
    const bool along = shade_ == Shade::kAlongLine;
    const bool shaded = shade_ != Shade::kNone && !along;
    const double c1 = std::cos(theta[2]), s1 = std::sin(theta[2]);
    const double c2 = std::cos(theta[3]), s2 = std::sin(theta[3]);
    const double inv_s = std::exp(-theta[4]);
    // n_j . n_k and its derivative: d rho / d phi_j = -sin(phi_j - phi_k) = -d rho / d phi_k.
    auto correlation = [](double phi_j, double phi_k) {
      const double rho = std::cos(phi_j - phi_k);
      return std::pair{std::clamp(rho, -0.999, 0.999),
                       std::abs(rho) < 0.999 ? -std::sin(phi_j - phi_k) : 0.0};
    };
    const auto [rho12, drho12] = correlation(theta[2], theta[3]);
    const SaddleBlur blur(rho12);
    const double phi_s = shaded ? theta[5] : 0;
    const auto [rho_s1, drho_s1] = correlation(phi_s, theta[2]);  // d / d phi_s
    const auto [rho_s2, drho_s2] = correlation(phi_s, theta[3]);
    const ShadedSaddleBlur shaded_blur(rho_s1, rho_s2);
    const ExactShadedSaddleBlur exact_blur(theta[2], theta[3], phi_s);
    const double cs = std::cos(phi_s), ss = std::sin(phi_s);
    const double f = shade_ == Shade::kNone ? 1.0 : theta[m - 1];
    // Per pixel: the light's mean and saddle columns before their linear terms, L and (L S)
    // blurred, and (if asked) their derivatives by theta.
    Eigen::Matrix<double, Eigen::Dynamic, 6> basis(n, 6);
    Eigen::MatrixXd d_light, d_saddle;  // n x m: d L / d theta, d (L S) / d theta
    if (jacobian) {
      if (shade_ != Shade::kNone) d_light.setZero(n, m);  // the light is 1 without a shade
      d_saddle.setZero(n, m);
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      const double dx = x_[i] - theta[0], dy = y_[i] - theta[1];
      const double a1 = (c1 * dx + s1 * dy) * inv_s, a2 = (c2 * dx + s2 * dy) * inv_s;
      const BlurredSaddle s12 = blur(a1, a2);
      // d a / d theta for the first five parameters (centre, phi_1, phi_2, log s).
      const double da1[5] = {-c1 * inv_s, -s1 * inv_s, (-s1 * dx + c1 * dy) * inv_s, 0, -a1};
      const double da2[5] = {-c2 * inv_s, -s2 * inv_s, 0, (-s2 * dx + c2 * dy) * inv_s, -a2};
      double light = 1, saddle = s12.value;
      if (jacobian) {
        for (int j = 0; j < 5; ++j) d_saddle(i, j) = s12.d_a * da1[j] + s12.d_b * da2[j];
        d_saddle(i, 2) += s12.d_rho * drho12;
        d_saddle(i, 3) -= s12.d_rho * drho12;
      }
      if (shaded) {
        // The shade: L = 1 - (1 - f) H_s blurred, H_s the half-plane beyond its edge, and the
        // shaded print blurred exactly, so that a shade's edge may run along or across a boundary
        // line.
        const double as = (cs * x_[i] + ss * y_[i] - theta[6]) * inv_s;
        const double cdf = 0.5 * std::erfc(-as / std::sqrt(2.0));
        // Within kExactReach blur sigmas of all three edges no closed form holds: the exact one.
        const bool near_all = std::max({std::abs(a1), std::abs(a2), std::abs(as)}) < kExactReach;
        const ExactShadedSaddle e = near_all ? exact_blur(a1, a2, as) : ExactShadedSaddle{};
        const BlurredShadedSaddle t = near_all ? BlurredShadedSaddle{.value = e.value,
                                                                     .d_a1 = e.d_a1,
                                                                     .d_a2 = e.d_a2,
                                                                     .d_as = e.d_as}
                                               : shaded_blur(a1, a2, as, s12);
        light = 1 - (1 - f) * cdf;
        saddle = s12.value - (1 - f) * t.value;
        if (jacobian) {
          // a_s by (log s, phi_s, rho_s); the correlations with the shade by (phi_1, phi_2, phi_s).
          const double das[3] = {-as, (-ss * x_[i] + cs * y_[i]) * inv_s, -inv_s};
          for (int j = 0; j < 5; ++j)
            d_saddle(i, j) -= (1 - f) * (t.d_a1 * da1[j] + t.d_a2 * da2[j]);
          d_saddle(i, 2) -= (1 - f) * (t.d_rho12 * drho12 - t.d_rho_s1 * drho_s1);
          d_saddle(i, 3) -= (1 - f) * (-t.d_rho12 * drho12 - t.d_rho_s2 * drho_s2);
          d_saddle(i, 4) -= (1 - f) * t.d_as * das[0];
          d_saddle(i, 5) =
              -(1 - f) * (t.d_as * das[1] + t.d_rho_s1 * drho_s1 + t.d_rho_s2 * drho_s2);
          d_saddle(i, 6) = -(1 - f) * t.d_as * das[2];
          d_saddle(i, 7) = t.value;
          if (near_all) {  // its angles' derivatives directly, the correlations' being zero
            d_saddle(i, 2) -= (1 - f) * e.d_phi1;
            d_saddle(i, 3) -= (1 - f) * e.d_phi2;
            d_saddle(i, 5) -= (1 - f) * e.d_phi_s;
          }
          const double dl_das = -(1 - f) * std::exp(-0.5 * as * as) / std::sqrt(2 * M_PI);
          d_light(i, 4) = dl_das * das[0];
          d_light(i, 5) = dl_das * das[1];
          d_light(i, 6) = dl_das * das[2];
          d_light(i, 7) = cdf;
        }
      }
      if (along) {
        // The shade's edge parallel to line k at d px from it: H(side (a_k + delta)) with
        // delta = d / s. Its product with the print, blurred, has a closed form in the print's
        // own blur (see AlongLineShade), exact however near the edge runs to the line.
        const int k = along_.line;
        const double ak = k == 0 ? a1 : a2, ao = k == 0 ? a2 : a1;
        const double* dak = k == 0 ? da1 : da2;
        const double* dao = k == 0 ? da2 : da1;
        const double delta = theta[5] * inv_s;
        // The print's blur at (a_k, a_o): s12 itself, its derivatives swapped for line 2.
        BlurredSaddle print = s12;
        if (k == 1) std::swap(print.d_a, print.d_b);
        const AlongLineShade t = AlongLineShade::Of(blur, print, ak, ao, delta, along_.side);
        const double x = along_.side * (ak + delta);
        const double cdf = 0.5 * std::erfc(-x / std::sqrt(2.0));
        light = 1 - (1 - f) * cdf;
        saddle = s12.value - (1 - f) * t.value;
        if (jacobian) {
          for (int j = 0; j < 5; ++j)
            d_saddle(i, j) -= (1 - f) * (t.d_ak * dak[j] + t.d_ao * dao[j]);
          d_saddle(i, 2) -= (1 - f) * t.d_rho * drho12;
          d_saddle(i, 3) += (1 - f) * t.d_rho * drho12;
          d_saddle(i, 4) -= (1 - f) * t.d_delta * -delta;
          d_saddle(i, 5) = -(1 - f) * t.d_delta * inv_s;
          d_saddle(i, 6) = t.value;
          const double dl_dx = -(1 - f) * std::exp(-0.5 * x * x) / std::sqrt(2 * M_PI);
          for (int j = 0; j < 5; ++j) d_light(i, j) = dl_dx * along_.side * dak[j];
          d_light(i, 4) += dl_dx * along_.side * -delta;
          d_light(i, 5) = dl_dx * along_.side * inv_s;
          d_light(i, 6) = cdf;
        }
      }
      basis.row(i) << light, x_[i] * light, y_[i] * light, saddle, x_[i] * saddle, y_[i] * saddle;
    }
    const Eigen::Map<const Eigen::VectorXd> w(weight_.data(), n);
    const Eigen::Map<const Eigen::VectorXd> y(value_.data(), n);
    const Eigen::Matrix<double, Eigen::Dynamic, 6> wb = w.asDiagonal() * basis;
    Eigen::Matrix<double, 6, 6> normal = basis.transpose() * wb;
    normal.diagonal().array() += 1e-12;
    const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> solver(normal);
    const Eigen::Matrix<double, 6, 1> light = solver.solve(wb.transpose() * y);
    light_ = light;
    light_normal_ = normal;
    light_theta_ = theta;
    const Eigen::VectorXd model = basis * light;
    *r = y - model;
    if (jacobian) {
      // Kaufman: J_j = -(I - P) (dB/dtheta_j) light, P the weighted projection on the basis.
      jacobian->resize(n, m);
      for (Eigen::Index i = 0; i < n; ++i) {
        const double mean = light[0] + light[1] * x_[i] + light[2] * y_[i];
        const double amplitude = light[3] + light[4] * x_[i] + light[5] * y_[i];
        jacobian->row(i) = -amplitude * d_saddle.row(i);
        if (shade_ != Shade::kNone) jacobian->row(i) -= mean * d_light.row(i);
      }
      *jacobian -= basis * solver.solve(wb.transpose() * *jacobian);
    }
    return r->dot(w.asDiagonal() * *r);
  }

  // Gauss-Newton with Levenberg damping; false if it fails or the centre wanders off.
  bool Solve() {
    if (x_.size() < 30) return false;
    const Eigen::Index m = theta_.size();
    Eigen::VectorXd r, r_trial;
    Eigen::MatrixXd jacobian;
    for (int robust_round = 0; robust_round < 3; ++robust_round) {
      double cost = Evaluate(theta_, &r, &jacobian);
      double lambda = 1e-4;
      for (int iteration = 0; iteration < 40; ++iteration) {
        const Eigen::Map<const Eigen::VectorXd> w(weight_.data(), Eigen::Index(weight_.size()));
        const Eigen::MatrixXd jtj = jacobian.transpose() * w.asDiagonal() * jacobian;
        const Eigen::VectorXd jtr = jacobian.transpose() * (w.array() * r.array()).matrix();
        bool improved = false, converged = false;
        for (int attempt = 0; attempt < 8 && !improved; ++attempt) {
          Eigen::MatrixXd a = jtj;
          a.diagonal() = a.diagonal() * (1 + lambda) + Eigen::VectorXd::Constant(m, 1e-12);
          Eigen::VectorXd g = jtr;
          HoldEdge(&a, &g);
          const Eigen::VectorXd delta = -a.ldlt().solve(g);
          Eigen::VectorXd trial = theta_ + delta;
          if (m > 5) trial[m - 1] = std::clamp(trial[m - 1], 0.0, 1.0);  // a shade only dims
          const double trial_cost = Evaluate(trial, &r_trial, nullptr);
          if (trial_cost <= cost) {
            converged =
                delta.head<2>().norm() < 1e-7 || cost - trial_cost <= kFunctionTolerance * cost;
            theta_ = trial;
            cost = Evaluate(theta_, &r, &jacobian);
            lambda = std::max(lambda * 0.1, 1e-9);
            improved = true;
          } else {
            lambda *= 10;
          }
        }
        if (!improved || converged) break;
      }
      if (!theta_.allFinite() || theta_.head<2>().norm() > 2.0) return false;
      std::vector<double> a(size_t(r.size()));
      for (Eigen::Index i = 0; i < r.size(); ++i) a[size_t(i)] = std::abs(r[i]);
      robust_rms_ = 1.4826 * Median(a);
      residuals_ = r;
      centre_sigma_ = CentreSigma(jacobian);
      const double scale = std::max(2.5 * robust_rms_, 1e-9);
      for (Eigen::Index i = 0; i < r.size(); ++i) {
        weight_[size_t(i)] = std::abs(r[i]) <= scale ? 1.0 : scale / std::abs(r[i]);
      }
      light_theta_.resize(0);
    }
    return true;
  }

  Eigen::Vector2d Centre() const { return origin_ + theta_.head<2>(); }
  // Whether the product fit found a real shade (a false edge fits a factor near 1).
  bool shadow() const { return shade_ != Shade::kNone && ShadeFactor() <= kMaxShadowFactor; }
  // The product fit's shadow edge in image coordinates, normal into the shade.
  Line ShadowEdge() const {
    VGM_CHECK(shade_ == Shade::kProduct || shade_ == Shade::kHeld);
    Line edge;
    edge.n = Eigen::Vector2d(std::cos(theta_[5]), std::sin(theta_[5]));
    edge.d = Eigen::Vector2d(-edge.n.y(), edge.n.x());
    edge.rho = theta_[6] + edge.n.dot(origin_);
    return edge;
  }
  double Sigma() const { return std::exp(theta_[4]); }
  double ShadeFactor() const { return theta_.size() > 5 ? theta_[theta_.size() - 1] : 1.0; }
  // The print at p in the same light: bright over dark level as the light terms give them there
  // (infinite where the dark level is not above 0, 0 where the pattern has reversed from the
  // centre's), and by how many standard errors bright - k dark exceeds 0 (the light terms'
  // covariance from the residuals' robust spread).
  struct PrintAt {
    double contrast;
    double sigmas_above;
  };
  std::vector<PrintAt> PrintAtPoints(const std::vector<Eigen::Vector2d>& points, double k) const {
    if (light_theta_.size() != theta_.size() || light_theta_ != theta_) {
      Eigen::VectorXd r;
      Evaluate(theta_, &r, nullptr);  // light_ for the final parameters and weights
    }
    const double sign = light_[3] < 0 ? -1.0 : 1.0;
    const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> normal(light_normal_);
    std::vector<PrintAt> out;
    for (const Eigen::Vector2d& p : points) {
      const Eigen::Vector3d x(1, p.x() - origin_.x(), p.y() - origin_.y());
      const double mean = x.dot(light_.head<3>()), half = sign * x.dot(light_.tail<3>());
      Eigen::Matrix<double, 6, 1> w;  // bright - k dark = (1 - k) mean + (1 + k) half
      w << (1 - k) * x, sign * (1 + k) * x;
      const double sd = robust_rms_ * std::sqrt(std::max(w.dot(normal.solve(w)), 0.0));
      out.push_back({half <= 0         ? 0.0
                     : mean - half > 0 ? (mean + half) / (mean - half)
                                       : 1e300,
                     w.dot(light_) / std::max(sd, 1e-300)});
    }
    return out;
  }
  double PrintContrast() const { return PrintAtPoints({origin_}, 1)[0].contrast; }
  double RobustRms() const { return robust_rms_; }
  // The centre's standard error along its worst direction, px.
  double CentreSigma() const { return centre_sigma_; }
  // The straight shade edge that best explains the window with this fit's lines and blur, by
  // exhaustive search: for each edge (every 3 degrees, every pixel of offset) the light on each
  // side is solved linearly and independently (a mean and a print amplitude, each linear in p),
  // which relaxes "the shade is one factor" so that every candidate costs one 12 x 12 solve. A
  // local search from where the gradients point misses a shade whose edge runs over dark squares,
  // along a boundary line or over the window's corners; this does not. Returns the edge (normal
  // into the dim side) and the shade factor the relaxed fit implies.
  std::optional<std::pair<Line, double>> ShadeEdgeBySearch() const {
    const size_t n = x_.size();
    if (n < 30) return std::nullopt;
    const double c1 = std::cos(theta_[2]), s1 = std::sin(theta_[2]);
    const double c2 = std::cos(theta_[3]), s2 = std::sin(theta_[3]);
    const double inv_s = std::exp(-theta_[4]);
    const SaddleBlur blur(std::clamp(c1 * c2 + s1 * s2, -0.999, 0.999));
    using Vector6 = Eigen::Matrix<double, 6, 1>;
    std::vector<Vector6> rows(n);
    double yy = 0;
    for (size_t i = 0; i < n; ++i) {
      const double dx = x_[i] - theta_[0], dy = y_[i] - theta_[1];
      const double saddle = blur((c1 * dx + s1 * dy) * inv_s, (c2 * dx + s2 * dy) * inv_s).value;
      rows[i] << 1, x_[i], y_[i], saddle, x_[i] * saddle, y_[i] * saddle;
      yy += weight_[i] * value_[i] * value_[i];
    }
    struct Candidate {
      double cost, angle, offset;
      Eigen::Matrix<double, 12, 1> light;
    };
    std::vector<Candidate> candidates;
    std::vector<double> along(n);
    for (int step = 0; step < 60; ++step) {
      const double angle = step * M_PI / 60, ca = std::cos(angle), sa = std::sin(angle);
      // Not along a line: an edge over dark squares is all but invisible, and one along a line
      // through them would explain a shaded bright square as well as the edge's true course,
      // yet take the line's own step (the gradients find a shade edge that truly runs along one).
      if (AngleDistance(angle, theta_[2]) < 0.5 * kMinLineAngle ||
          AngleDistance(angle, theta_[3]) < 0.5 * kMinLineAngle) {
        continue;
      }
      double lo = 1e300, hi = -1e300;
      for (size_t i = 0; i < n; ++i) {
        along[i] = ca * x_[i] + sa * y_[i];
        lo = std::min(lo, along[i]);
        hi = std::max(hi, along[i]);
      }
      // Each side keeps a tenth of the window's width: a split at the rim fits a few odd pixels.
      const double margin = 0.1 * (hi - lo);
      for (double offset = lo + margin; offset <= hi - margin; offset += 1.0) {
        Eigen::Matrix<double, 12, 12> normal = Eigen::Matrix<double, 12, 12>::Zero();
        Eigen::Matrix<double, 12, 1> rhs = Eigen::Matrix<double, 12, 1>::Zero();
        for (size_t i = 0; i < n; ++i) {
          const double phi = 0.5 * std::erfc(-(along[i] - offset) * inv_s / std::sqrt(2.0));
          const double w = weight_[i];
          const Eigen::Matrix<double, 6, 6> outer = w * rows[i] * rows[i].transpose();
          normal.topLeftCorner<6, 6>() += outer;
          normal.bottomLeftCorner<6, 6>() += phi * outer;
          normal.bottomRightCorner<6, 6>() += phi * phi * outer;
          rhs.head<6>() += w * value_[i] * rows[i];
          rhs.tail<6>() += w * phi * value_[i] * rows[i];
        }
        normal.topRightCorner<6, 6>() = normal.bottomLeftCorner<6, 6>().transpose();
        normal.diagonal().array() += 1e-12;
        const Eigen::Matrix<double, 12, 1> light = normal.ldlt().solve(rhs);
        candidates.push_back({yy - rhs.dot(light), angle, offset, light});
      }
    }
    if (candidates.empty()) return std::nullopt;
    // Over dark squares the pixels barely tell one course of the edge from another: among the
    // edges whose cost is within a few noise variances of the least, the one farthest from both
    // lines, which leaves them clearest.
    double least = 1e300;
    for (const Candidate& c : candidates) least = std::min(least, c.cost);
    const double tie = least + 4 * std::max(least, 0.0) / double(n);
    const Candidate* chosen = nullptr;
    double clearest = -1;
    for (const Candidate& c : candidates) {
      if (!(c.cost <= tie)) continue;
      const double apart =
          std::min(AngleDistance(c.angle, theta_[2]), AngleDistance(c.angle, theta_[3]));
      if (apart > clearest) {
        clearest = apart;
        chosen = &c;
      }
    }
    const double best_angle = chosen->angle, best_offset = chosen->offset;
    const Eigen::Matrix<double, 12, 1>& best_light = chosen->light;
    // The print amplitude beyond the edge over that before it: the shade factor, or its inverse
    // when the dim side is the near one.
    const double before = best_light[3], beyond = best_light[3] + best_light[9];
    if (!(std::abs(before) > 0) || !(beyond / before > 0)) return std::nullopt;
    double ratio = beyond / before;
    Line edge;
    edge.n = Eigen::Vector2d(std::cos(best_angle), std::sin(best_angle));
    edge.rho = best_offset + edge.n.dot(origin_);
    if (ratio > 1) {
      edge.n = -edge.n;
      edge.rho = -edge.rho;
      ratio = 1 / ratio;
    }
    edge.d = Eigen::Vector2d(-edge.n.y(), edge.n.x());
    return std::pair{edge, ratio};
  }
  // The share of the window's pixels the final fit misses by more than `threshold`.
  double OutlierFraction(double threshold) const {
    Eigen::Index outliers = 0;
    for (Eigen::Index i = 0; i < residuals_.size(); ++i)
      outliers += std::abs(residuals_[i]) > threshold;
    return residuals_.size() > 0 ? double(outliers) / double(residuals_.size()) : 1.0;
  }

 private:
  // The held fit keeps its edge where it was placed: the edge's two parameters leave a
  // normal matrix (their rows and columns become the identity's) and the gradient.
  void HoldEdge(Eigen::MatrixXd* normal, Eigen::VectorXd* gradient) const {
    if (shade_ != Shade::kHeld) return;
    for (int j : {5, 6}) {
      normal->row(j).setZero();
      normal->col(j).setZero();
      (*normal)(j, j) = 1;
      if (gradient != nullptr) (*gradient)[j] = 0;
    }
  }

  // The centre's standard error along its worst direction: the Gauss-Newton covariance of the
  // nonlinear parameters (the light projected out; a held edge has no variance) scaled by the
  // residuals' robust spread. A direction the pixels do not constrain must show as a large
  // variance, not be dropped as a pseudo-inverse would: the information is scaled to a unit
  // diagonal and inverted.
  double CentreSigma(const Eigen::MatrixXd& jacobian) const {
    const Eigen::Map<const Eigen::VectorXd> w(weight_.data(), Eigen::Index(weight_.size()));
    Eigen::MatrixXd information = jacobian.transpose() * w.asDiagonal() * jacobian;
    HoldEdge(&information, nullptr);
    const Eigen::VectorXd scale =
        information.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
    const Eigen::MatrixXd unit = scale.asDiagonal() * information * scale.asDiagonal();
    const Eigen::MatrixXd covariance =
        scale.asDiagonal() *
        unit.ldlt().solve(Eigen::MatrixXd::Identity(unit.rows(), unit.cols())) *
        scale.asDiagonal() * robust_rms_ * robust_rms_;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(covariance.topLeftCorner<2, 2>());
    return std::sqrt(std::max(0.0, eigen.eigenvalues()[1]));
  }

  Eigen::Vector2d origin_;
  Shade shade_ = Shade::kNone;
  AlongLine along_ = {0, 1};
  std::vector<double> x_, y_, value_, weight_;
  Eigen::VectorXd theta_;
  Eigen::VectorXd residuals_;
  double robust_rms_ = 0;
  double centre_sigma_ = 0;
  mutable Eigen::Matrix<double, 6, 1> light_ = Eigen::Matrix<double, 6, 1>::Zero();
  mutable Eigen::Matrix<double, 6, 6> light_normal_ = Eigen::Matrix<double, 6, 6>::Identity();
  // The parameters light_ and light_normal_ were solved for, with the present weights (emptied
  // when the weights change).
  mutable Eigen::VectorXd light_theta_;
};

// The boundary lines through a candidate: fitted around it in a window of w0 px, then in one
// sized to the plate, and tested for a saddle's shape; the reason in *why when they fail, and
// *not_a_saddle set when the lines were found but their shape is not a saddle's (an edge that
// does not reverse, ends at the centre or on one side only), which no wider look changes.
struct LineStage {
  Fit fit;
  Extents extents;
  double w = 0, inside = 0;
};
std::optional<LineStage> FitBoundaryLines(const Region& region, const Eigen::Vector2d& start,
                                          double w0, std::string* why, bool* not_a_saddle) {
  std::optional<Fit> fit = Refine(region, start, w0, why, not_a_saddle);
  if (!fit) return std::nullopt;
  if (std::min(fit->lines[0].flip, fit->lines[1].flip) < kMinFlip) {
    *why = "an edge does not reverse at the centre: a corner or an edge, not a saddle";
    *not_a_saddle = true;
    return std::nullopt;
  }
  const double limit = 90;
  Extents extents = MeasureExtents(region, *fit, limit);
  double min_extent = 1e300;
  for (auto& line : extents.e) min_extent = std::min({min_extent, line[0], line[1]});
  if (min_extent < kMinExtentPx) {
    *why = "a boundary line ends within " + FormatDouble(kMinExtentPx) + " px of the centre";
    *not_a_saddle = true;
    return std::nullopt;
  }
  // The plate's border runs parallel to each line at (extent) x sin(angle between the lines)
  // from the centre: the windows stay inside that.
  const double inside = min_extent * std::sin(fit->angle);
  const double w = std::clamp(0.6 * inside, 3.5, 40.0);
  fit = Refine(region, fit->c, w, why, not_a_saddle);
  if (!fit) return std::nullopt;
  extents = MeasureExtents(region, *fit, limit);
  const Line* l = fit->lines;
  const double flip = std::min(l[0].flip, l[1].flip);
  if (flip < kMinFlip) {
    *why = "an edge does not reverse at the centre (" + FormatDouble(flip) + " < " +
           FormatDouble(kMinFlip) + "): a corner or an edge, not a saddle";
    *not_a_saddle = true;
    return std::nullopt;
  }
  // Each boundary line continues through the centre (a shadow may weaken one side): a T or L
  // junction has a line on one side only.
  for (int k = 0; k < 2; ++k) {
    const double weak = std::min(extents.peak[k][0], extents.peak[k][1]);
    const double strong = std::max(extents.peak[k][0], extents.peak[k][1]);
    if (!(weak >= kMinSideRatio * strong)) {
      *why = "an edge stops at the centre: a T or L junction, not a saddle";
      *not_a_saddle = true;
      return std::nullopt;
    }
  }
  if (fit->explained < kMinExplained) {
    *why = "the two edges explain " + FormatDouble(fit->explained) + " of the gradient energy (< " +
           FormatDouble(kMinExplained) + ")";
    return std::nullopt;
  }
  return LineStage{*fit, extents, w, inside};
}

// Verifies a candidate saddle and measures it; the reason in *why when it is not the fiducial.
std::optional<FiducialDetection> Verify(const Region& region, const Eigen::Vector2d& start,
                                        double quantum, std::string* why) {
  // The lines are looked for in a window of 6 px first, then of 10 and 14: near the centre a
  // blurred corner of a lit bright square, whose opposite square is in shade, bends the
  // gradients toward its diagonal, and only a wider look sees both lines straight. A wider look
  // is taken only where the lines were not found; lines found in a shape that is not a
  // saddle's (a plate's border meeting a boundary line: a T junction) are refused as they are.
  // Each look reads the saddle the candidate marks, not another junction within its reach: its
  // centre must settle within 6 px of the candidate.
  constexpr double kFirstLookPx = 6.0;
  std::optional<LineStage> stage;
  for (const double w0 : {kFirstLookPx, 10.0, 14.0}) {
    std::string reason;
    bool not_a_saddle = false;
    stage = FitBoundaryLines(region, start, w0, &reason, &not_a_saddle);
    if (stage && (stage->fit.c - start).norm() > kFirstLookPx) {
      reason = "the edges cross " + FormatDouble((stage->fit.c - start).norm()) +
               " px from the candidate";
      stage.reset();
    }
    if (stage) break;
    if (why->empty()) *why = reason;
    if (not_a_saddle) break;
  }
  if (!stage) return std::nullopt;
  why->clear();
  std::optional<Fit> fit = stage->fit;
  Extents& extents = stage->extents;
  const double w = stage->w, inside = stage->inside;
  const Line* l = fit->lines;
  const double flip = std::min(l[0].flip, l[1].flip);

  FiducialDetection out;
  out.uv = fit->c;
  out.window_px = w;
  out.line_angle = fit->angle;
  out.explained = fit->explained;

  // Quadrant levels and the noise, from the raw pixels away from both lines.
  const double clear = std::max(2.0, 2 * std::max(l[0].rms, l[1].rms));
  std::vector<double> levels[4], residuals;
  int saturated = 0, in_window = 0;
  auto measure = [&](double radius) {
    for (auto& level : levels) level.clear();
    residuals.clear();
    saturated = in_window = 0;
    for (int v = int(std::ceil(fit->c.y() - radius)); v <= int(std::floor(fit->c.y() + radius));
         ++v) {
      for (int u = int(std::ceil(fit->c.x() - radius)); u <= int(std::floor(fit->c.x() + radius));
           ++u) {
        const Eigen::Vector2d p(u, v);
        if ((p - fit->c).squaredNorm() > radius * radius) continue;
        ++in_window;
        const double value = region.Raw(u, v);
        if (value >= 1.0) ++saturated;
        const double s0 = l[0].n.dot(p) - l[0].rho, s1 = l[1].n.dot(p) - l[1].rho;
        if (std::abs(s0) < clear || std::abs(s1) < clear) continue;
        levels[(s0 > 0 ? 0 : 2) + ((s0 > 0) == (s1 > 0) ? 0 : 1)].push_back(value);
        const double around[4] = {region.Raw(u - 1, v), region.Raw(u + 1, v), region.Raw(u, v - 1),
                                  region.Raw(u, v + 1)};
        if (value < 1.0 && *std::max_element(around, around + 4) < 1.0) {  // clipped: no noise
          residuals.push_back(value - 0.25 * (around[0] + around[1] + around[2] + around[3]));
        }
      }
    }
  };
  measure(w);
  // A small plate's window leaves few pixels clear of both lines: the quadrants are measured out
  // to the plate's border instead (parallel to each line at the other's extent, `inside`, less
  // a blurred edge's width and the Laplacian's reach).
  const bool too_few = residuals.size() < 10 ||
                       std::any_of(levels, levels + 4, [](const auto& v) { return v.size() < 3; });
  if (too_few && inside - 3 > w) measure(inside - 3);
  if (double(saturated) > kMaxSaturated * in_window) {
    *why = "saturated: " + FormatDouble(std::round(100.0 * saturated / in_window)) +
           " % of the pixels around the centre are at full scale";
    return std::nullopt;
  }
  if (residuals.size() < 10) {
    *why = "too few unsaturated pixels to measure the noise";
    return std::nullopt;
  }
  for (auto& level : levels) {
    if (level.size() < 3) {
      *why = "a quadrant has too few pixels to measure";
      return std::nullopt;
    }
  }
  // levels[0], levels[2] are opposite quadrants (one colour), levels[1], levels[3] the other.
  const double m[4] = {Median(levels[0]), Median(levels[1]), Median(levels[2]), Median(levels[3])};
  double contrast = std::min(m[0], m[2]) - std::max(m[1], m[3]);
  contrast = std::max(contrast, std::min(m[1], m[3]) - std::max(m[0], m[2]));
  if (!(contrast > 0)) {
    *why = "the quadrants do not alternate dark and bright";
    return std::nullopt;
  }
  // x - mean(4 neighbours) has 1.25 times the pixel variance. The floor is the quantisation noise.
  out.noise = std::max(MadSigma(residuals) / std::sqrt(1.25), quantum / std::sqrt(12.0));
  out.contrast = contrast;
  // The strength asked of the saddle is the lit pair's: a bright square wholly in shade (f down
  // to 0.2) takes the weaker pair's contrast below 10 noise sigmas while the lit square's steps
  // stand far above them. The alternation above still holds the weaker pair to its order.
  const bool bright_02 = std::min(m[0], m[2]) > std::max(m[1], m[3]);
  const double strong = bright_02 ? std::max(m[0], m[2]) - std::max(m[1], m[3])
                                  : std::max(m[1], m[3]) - std::max(m[0], m[2]);
  const double snr = strong / out.noise;
  if (snr < kMinSnr) {
    *why = "contrast " + FormatDouble(strong) + " is only " + FormatDouble(snr) +
           " times the noise (< " + FormatDouble(kMinSnr) + ")";
    return std::nullopt;
  }
  // A step of height h blurred by a Gaussian of sigma s peaks at h / (s sqrt(2 pi)).
  const double step = 0.5 *
                      (std::abs(m[0] - m[1]) + std::abs(m[2] - m[3]) + std::abs(m[0] - m[3]) +
                       std::abs(m[2] - m[1])) /
                      2;
  const double peak =
      0.25 * (extents.peak[0][0] + extents.peak[0][1] + extents.peak[1][0] + extents.peak[1][1]);
  const double sigma_total = peak > 0 ? step / (peak * std::sqrt(2 * M_PI)) : 1e300;
  out.edge_sigma_px =
      std::sqrt(std::max(0.0, sigma_total * sigma_total - kSmoothSigmaPx * kSmoothSigmaPx));
  if (out.edge_sigma_px > 2 * kMaxEdgeSigmaPx) {  // a rough early look; the fit decides
    *why = "the edges are too soft (blur sigma about " + FormatDouble(out.edge_sigma_px) + " px)";
    return std::nullopt;
  }
  // Where the lines end bounds the visible quadrants: quadrant (i, j) spans about e[0][i] by
  // e[1][j], the whole plate max(e[0]) by max(e[1]) per quadrant.
  const double E0 = std::max(extents.e[0][0], extents.e[0][1]);
  const double E1 = std::max(extents.e[1][0], extents.e[1][1]);
  double visible = 0;
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) visible += extents.e[0][i] * extents.e[1][j];
  }
  out.visible_fraction = visible / (4 * E0 * E1);
  if (out.visible_fraction < kMinVisible) {
    *why = "the plate is mostly hidden (about " +
           FormatDouble(std::round(100 * out.visible_fraction)) + " % visible)";
    return std::nullopt;
  }
  // Refine by the model fit in the largest window that stays inside the four quadrants.
  // Its window reaches to within a blurred edge's width of the border parallel to each line,
  // which lies at the other line's extent times the sine of their angle.
  const double sigma_guess = std::clamp(std::hypot(out.edge_sigma_px, 0.3), 0.5, kMaxEdgeSigmaPx);
  const double margin = 2.5 * sigma_guess + 0.5;
  double half_width[2];
  for (int k = 0; k < 2; ++k) {
    const double other = std::min(extents.e[1 - k][0], extents.e[1 - k][1]);
    half_width[k] = std::min(other * std::sin(fit->angle) - margin, kMaxModelRadiusPx);
  }
  if (std::min(half_width[0], half_width[1]) < 1.5) {
    *why = "the quadrants are too small or too foreshortened here to fit the checker";
    return std::nullopt;
  }
  fit->shadow = FindShadowEdge(region, *fit, half_width, sigma_guess);
  const double outlier_threshold = 3 * out.noise + kModelError * contrast;
  std::optional<SaddleModelFit> product;  // replaced by the search's fit if that one is kept
  product.emplace(region, *fit, half_width, sigma_guess, SaddleModelFit::Shade::kProduct);
  const bool first_solved = product->Solve();
  // A shade the gradients missed, or placed wrongly (a fit then settles on a faint shade where
  // the edge is not), leaves its mark in the residuals of a fit without one: its edge is looked
  // for there, and kept if the fit with it explains the window.
  std::optional<Line> searched_edge;  // where the search put the edge, if its fit was kept
  if (first_solved && product->OutlierFraction(outlier_threshold) > kMaxOutliers) {
    std::optional<SaddleModelFit> plain;
    if (fit->shadow) {
      plain.emplace(region, *fit, half_width, product->Sigma(), SaddleModelFit::Shade::kNone);
      if (!plain->Solve()) plain.reset();
    }
    const SaddleModelFit& unshaded = plain ? *plain : *product;
    if (auto found = unshaded.ShadeEdgeBySearch()) {
      Fit with_edge = *fit;
      with_edge.shadow = found->first;
      SaddleModelFit retry(region, with_edge, half_width, unshaded.Sigma(),
                           SaddleModelFit::Shade::kProduct, std::clamp(found->second, 0.05, 0.95));
      if (retry.Solve() && retry.shadow() &&
          retry.OutlierFraction(outlier_threshold) <= kMaxOutliers) {
        *fit = with_edge;
        searched_edge = found->first;
        product.emplace(std::move(retry));
      }
    }
  }
  // A shade a fit finds not real (f > 0.9) is dropped and the checker fitted without it: its
  // parameters would only lend the model freedom to explain texture or a light gradient.
  auto drop_shade = [&](double sigma) {
    fit->shadow.reset();
    product.emplace(region, *fit, half_width, sigma, SaddleModelFit::Shade::kNone);
    return product->Solve();
  };
  if (first_solved && fit->shadow && !product->shadow() && !drop_shade(product->Sigma())) {
    *why = "the checker model does not fit the pixels around the centre";
    return std::nullopt;
  }
  // The checker fitted with a shade whose edge runs parallel to each line, on either side, at a
  // free offset: the forms a shade along a line can take.
  auto along_line_fits = [&](double sigma) {
    std::vector<SaddleModelFit> solved;
    for (int line = 0; line < 2; ++line) {
      for (int side : {1, -1}) {
        SaddleModelFit candidate(region, *fit, half_width, sigma, SaddleModelFit::Shade::kAlongLine,
                                 0.5, {line, side});
        if (candidate.Solve() && candidate.shadow()) solved.push_back(std::move(candidate));
      }
    }
    return solved;
  };
  // Another fit that explains the window nearly as well (within twice the share of pixels
  // allowed unexplained, and with a robust rms at most `rms_ratio` times this one's) yet puts
  // the centre elsewhere (more than two standard errors of either away).
  auto explained_elsewhere = [&](const SaddleModelFit& best,
                                 const std::vector<SaddleModelFit>& others, double rms_ratio) {
    return std::any_of(others.begin(), others.end(), [&](const SaddleModelFit& other) {
      return other.OutlierFraction(outlier_threshold) <= 2 * kMaxOutliers &&
             other.RobustRms() <= rms_ratio * best.RobustRms() &&
             (other.Centre() - best.Centre()).norm() >
                 2 * std::max(other.CentreSigma(), best.CentreSigma());
    });
  };
  const SaddleModelFit& first = *product;
  // A real shade (or one whose first fit failed): the final fit, with the edge where the first
  // fit put it (else where the gradients did), measures the centre. Each boundary line must keep
  // some length clear of the shade edge's blur: where the edge runs along a line within its blur,
  // the print's step and the shade's merge into one, and their places trade off against each
  // other by more than the fit's standard error (measured: centres 0.2-0.5 px off where none of
  // a line was clear).
  std::optional<SaddleModelFit> held;
  if (fit->shadow && (!first_solved || first.shadow())) {
    if (first_solved) {
      fit->shadow = first.ShadowEdge();
      fit->c = first.Centre();
    }
    const double sigma = first_solved ? first.Sigma() : sigma_guess;
    const double band = SaddleModelFit::BandHalfWidth(sigma);
    const double reach =
        std::hypot(half_width[0], half_width[1]) / std::max(std::sin(fit->angle), 0.2);
    // The shortest length of a line in the window and outside the blur of the edge.
    auto clear_px = [&](const Line& edge) {
      double shortest = 1e300;
      for (const Line& line : fit->lines) {
        double length = 0;
        for (double t = -reach; t <= reach; t += 0.25) {
          const Eigen::Vector2d p = fit->c + t * line.d;
          length +=
              0.25 * (InWindow(*fit, half_width, p) && std::abs(edge.n.dot(p) - edge.rho) >= band);
        }
        shortest = std::min(shortest, length);
      }
      return shortest;
    };
    double min_clear_px = clear_px(*fit->shadow);
    // An edge over dark squares is all but invisible, and the first fit may slide it along a
    // line where it costs nothing: the search's course, held, is then the one to measure with.
    if (min_clear_px < kMinClearLinePx && searched_edge &&
        clear_px(*searched_edge) >= kMinClearLinePx) {
      fit->shadow = searched_edge;
      min_clear_px = clear_px(*searched_edge);
    }
    if (min_clear_px < kMinClearLinePx) {
      // The edge runs along a line within its blur, where the print's step and the shade's
      // merge and their places can trade off. The shade is held where the free fit put it when
      // that fit explains the window and no shade along a line explains it nearly as well with
      // the centre elsewhere. Otherwise it is not used: the checker is fitted without it and
      // the tests below decide. A real one leaves its mark there; a false one (a faint edge, a
      // lens's curvature of a line, which an edge along the line can mimic) does not.
      SaddleModelFit trial(region, *fit, half_width, sigma, SaddleModelFit::Shade::kHeld,
                           first_solved ? first.ShadeFactor() : 0.5);
      if (trial.Solve() && trial.shadow() &&
          trial.OutlierFraction(outlier_threshold) <= kMaxOutliers &&
          !explained_elsewhere(trial, along_line_fits(trial.Sigma()), kNearlyAsWellRms)) {
        held.emplace(std::move(trial));
      } else if (!drop_shade(sigma)) {
        *why = "a shadow edge covers a boundary line: " + FormatDouble(std::round(min_clear_px)) +
               " px of it clear of the shade's blur (< " + FormatDouble(kMinClearLinePx) + " px)";
        return std::nullopt;
      }
    } else {
      held.emplace(region, *fit, half_width, sigma, SaddleModelFit::Shade::kHeld,
                   first_solved ? first.ShadeFactor() : 0.5);
      if (!held->Solve()) {
        *why = "the checker model does not fit the pixels around the centre and its shadow";
        return std::nullopt;
      }
      // The shade measured with its edge's surroundings chosen again may prove not real.
      if (!held->shadow()) {
        const double held_sigma = held->Sigma();
        held.reset();
        if (!drop_shade(held_sigma)) {
          *why = "the checker model does not fit the pixels around the centre";
          return std::nullopt;
        }
      }
    }
  } else if (!first_solved) {
    *why = "the checker model does not fit the pixels around the centre";
    return std::nullopt;
  }
  // A shade whose edge runs along a boundary line, within its blur, is one the forms above
  // cannot tell from the line's own step: the search keeps away from the lines, the general
  // form degenerates as the edge turns parallel to one, and the clear-line test drops it (the
  // edge on a line through the centre was refused, "48 % of the pixels do not fit"). So where
  // the fit without a usable shade leaves the window unexplained, an edge parallel to each line,
  // on either side and at a free offset, is tried, and the best that explains the window kept.
  std::optional<SaddleModelFit> along;
  if (!held && product->OutlierFraction(outlier_threshold) > kMaxOutliers) {
    const std::vector<SaddleModelFit> solved = along_line_fits(product->Sigma());
    const SaddleModelFit* best = nullptr;
    for (const SaddleModelFit& candidate : solved) {
      if (candidate.OutlierFraction(outlier_threshold) <= kMaxOutliers &&
          (best == nullptr || candidate.RobustRms() < best->RobustRms())) {
        best = &candidate;
      }
    }
    // Another edge that explains the window nearly as well yet puts the centre elsewhere is the
    // ambiguity of a bright square wholly in shade whose edge runs over the dark squares, where
    // it can be taken along either line: neither is used. (Whatever the others' rms: the best
    // has the least among those that explain the window.)
    const bool ambiguous =
        best != nullptr &&
        explained_elsewhere(*best, solved, std::numeric_limits<double>::infinity());
    if (best != nullptr && !ambiguous) along.emplace(*best);
  }
  const SaddleModelFit& model = along ? *along : held ? *held : *product;
  out.uv = model.Centre();
  // With a shade, the fit that placed its edge also says how well the edge and the lines are
  // told apart (the final fit holds the edge).
  out.uv_sigma_px = std::max(model.CentreSigma(), held ? product->CentreSigma() : 0.0);
  out.shadow_edge = held.has_value() || along.has_value();
  out.edge_sigma_px = model.Sigma();
  out.print_contrast = model.PrintContrast();
  if (out.edge_sigma_px > kMaxEdgeSigmaPx) {
    *why = "the edges are too soft (blur sigma " + FormatDouble(out.edge_sigma_px) + " px > " +
           FormatDouble(kMaxEdgeSigmaPx) + ")";
    return std::nullopt;
  }
  if (out.print_contrast < kMinPrintContrast) {
    *why = "bright and dark quadrants differ by " + FormatDouble(out.print_contrast) +
           " : 1 in the same light, not a black-on-white print (>= " +
           FormatDouble(kMinPrintContrast) + " : 1)";
    return std::nullopt;
  }
  if (out.uv_sigma_px > kMaxCentreSigmaPx) {
    *why = "the pixels fix the centre only to " + FormatDouble(out.uv_sigma_px) + " px (> " +
           FormatDouble(kMaxCentreSigmaPx) + " px, one standard error)";
    return std::nullopt;
  }
  out.fit_rms = model.RobustRms();
  const double outliers = model.OutlierFraction(outlier_threshold);
  if (outliers > kMaxOutliers) {
    *why = FormatDouble(std::round(100 * outliers)) +
           " % of the pixels around the centre do not fit the checker (> " +
           FormatDouble(100 * kMaxOutliers) + " %): partly hidden or something else in the window";
    return std::nullopt;
  }
  if (out.fit_rms > kMaxFitRmsOverNoise * out.noise + kModelError * contrast) {
    *why = "the checker model leaves residuals of " + FormatDouble(out.fit_rms) + ", " +
           FormatDouble(out.fit_rms / out.noise) +
           " times the noise: something else is in the window";
    return std::nullopt;
  }
  // One print all along both lines, to the window's edge (the contrast is monotonic along a line,
  // so its ends bound it): not below kMinPrintContrast by more than kPrintSigmas standard errors.
  // Where a link's face and the ground behind a plate continue its checker past an edge, the
  // edge's midpoint is a saddle too, half its window the scene's and the contrast there the
  // scene's (docs/imaging.md: such readings were 14-21 px off).
  std::vector<Eigen::Vector2d> line_ends;
  for (int k = 0; k < 2; ++k) {
    const double t = half_width[1 - k] / std::sin(fit->angle);
    for (const int side : {1, -1}) line_ends.push_back(out.uv + side * t * fit->lines[k].d);
  }
  const std::vector<SaddleModelFit::PrintAt> line_print =
      model.PrintAtPoints(line_ends, kMinPrintContrast);
  for (size_t i = 0; i < line_print.size(); ++i) {
    if (line_print[i].sigmas_above < -kPrintSigmas) {
      *why = "the print's contrast falls to " +
             FormatDouble(std::round(10 * line_print[i].contrast) / 10) +
             " : 1 along a boundary line, " +
             FormatDouble(std::round((line_ends[i] - out.uv).norm())) +
             " px from the centre (below " + FormatDouble(kMinPrintContrast) + " : 1 by " +
             FormatDouble(std::round(-line_print[i].sigmas_above)) +
             " standard errors): not one black-on-white print across the window";
      return std::nullopt;
    }
  }
  out.confidence =
      std::min(1.0, fit->explained / 0.8) * flip * std::min(1.0, snr / 30.0) * out.visible_fraction;
  return out;
}

}  // namespace

StatusOr<FiducialDetection> DetectFiducial(const GrayImage& image, const DetectOptions& options) {
  VGM_CHECK(image.pixels.size() == size_t(image.width) * image.height);
  if (options.near) {
    if (!options.near->allFinite()) return InvalidInput("the search centre is not finite");
    if (!(options.radius_px > 0 && options.radius_px <= 4096)) {
      return InvalidInput("the search radius " + FormatDouble(options.radius_px) +
                          " px is outside (0, 4096] px");
    }
  }
  if (options.near && (options.near->x() < -options.radius_px ||
                       options.near->x() > image.width - 1 + options.radius_px ||
                       options.near->y() < -options.radius_px ||
                       options.near->y() > image.height - 1 + options.radius_px)) {
    return NoSolution("fiducial not found: the search window is outside the image");
  }
  // The region analysed: the search window plus room for the fit and the line extents.
  int u0 = 0, v0 = 0, u1 = image.width - 1, v1 = image.height - 1;
  if (options.near) {
    const double reach = options.radius_px + 100;
    u0 = std::max(u0, int(std::floor(options.near->x() - reach)));
    v0 = std::max(v0, int(std::floor(options.near->y() - reach)));
    u1 = std::min(u1, int(std::ceil(options.near->x() + reach)));
    v1 = std::min(v1, int(std::ceil(options.near->y() + reach)));
  }
  if (u1 - u0 < 16 || v1 - v0 < 16) {
    return NoSolution("fiducial not found: the search window is outside the image or too small");
  }
  Region region;
  region.u0 = u0;
  region.v0 = v0;
  region.image = &image;
  region.scale = 1.0f / image.FullScale();
  const cv::Mat pixels(image.height, image.width, CV_16U,
                       const_cast<uint16_t*>(image.pixels.data()));
  pixels(cv::Rect(u0, v0, u1 - u0 + 1, v1 - v0 + 1)).convertTo(region.smooth, CV_32F, region.scale);
  cv::GaussianBlur(region.smooth, region.smooth, cv::Size(0, 0), kSmoothSigmaPx, 0,
                   cv::BORDER_REPLICATE);

  // ChESS response over the search window.
  const cv::Mat& s = region.smooth;
  const int cols = s.cols, rows = s.rows;
  int su0 = 6, sv0 = 6, su1 = cols - 7, sv1 = rows - 7;
  if (options.near) {
    su0 = std::max(su0, int(std::floor(options.near->x() - options.radius_px)) - u0);
    sv0 = std::max(sv0, int(std::floor(options.near->y() - options.radius_px)) - v0);
    su1 = std::min(su1, int(std::ceil(options.near->x() + options.radius_px)) - u0);
    sv1 = std::min(sv1, int(std::ceil(options.near->y() + options.radius_px)) - v0);
  }
  if (su1 <= su0 || sv1 <= sv0) {
    return NoSolution("fiducial not found: the search window is outside the image");
  }
  // ChESS response, keeping the strongest few thousand in a heap (weakest on top).
  constexpr size_t kRanked = 4000;
  auto stronger = [](const std::pair<float, int>& a, const std::pair<float, int>& b) {
    return a.first > b.first || (a.first == b.first && a.second < b.second);
  };
  std::vector<std::pair<float, int>> ranked;
  ranked.reserve(kRanked);
  std::array<int, 16> offsets;
  const int stride = int(s.step1());
  for (int k = 0; k < 16; ++k) offsets[k] = kRing[k][1] * stride + kRing[k][0];
  for (int v = sv0; v <= sv1; ++v) {
    const float* row = s.ptr<float>(v);
    for (int u = su0; u <= su1; ++u) {
      const float* c = row + u;
      float ring[16];
      float sum = 0;
      for (int k = 0; k < 16; ++k) {
        ring[k] = c[offsets[k]];
        sum += ring[k];
      }
      float sum_response = 0, diff_response = 0;
      for (int k = 0; k < 4; ++k) {
        sum_response += std::abs(ring[k] + ring[k + 8] - ring[k + 4] - ring[k + 12]);
      }
      for (int k = 0; k < 8; ++k) diff_response += std::abs(ring[k] - ring[k + 8]);
      const float local = (c[0] + c[1] + c[-1] + c[stride] + c[-stride]) / 5;
      const float r = sum_response - diff_response - std::abs(sum - 16 * local);
      if (!(r > 0)) continue;
      const std::pair<float, int> entry{r, v * cols + u};
      if (ranked.size() < kRanked) {
        ranked.push_back(entry);
        std::push_heap(ranked.begin(), ranked.end(), stronger);
      } else if (stronger(entry, ranked.front())) {
        std::pop_heap(ranked.begin(), ranked.end(), stronger);
        ranked.back() = entry;
        std::push_heap(ranked.begin(), ranked.end(), stronger);
      }
    }
  }
  if (ranked.empty()) {
    return NoSolution("fiducial not found: no saddle-like point in the search window");
  }
  std::sort(ranked.begin(), ranked.end(), stronger);
  std::vector<Eigen::Vector2d> candidates;
  for (const auto& [r, index] : ranked) {
    const Eigen::Vector2d at(index % cols + u0, index / cols + v0);
    bool apart = true;
    for (const auto& other : candidates) apart = apart && (other - at).squaredNorm() > 9.0;
    if (apart) candidates.push_back(at);
    if (candidates.size() == kMaxCandidates) break;
  }

  std::optional<FiducialDetection> best;
  std::string first_reason;
  const Eigen::Vector2d first_at = candidates.front();
  for (const Eigen::Vector2d& at : candidates) {
    std::string why;
    auto found = Verify(region, at, image.QuantumStep(), &why);
    if (found && options.near && (found->uv - *options.near).norm() > options.radius_px) {
      found.reset();
      why = "the saddle lies outside the search radius";
    }
    if (!found) {
      if (first_reason.empty()) first_reason = why;
      continue;
    }
    // Candidates come strongest first, and a checker's saddle responds more strongly than
    // texture: the first that passes every test is the fiducial.
    best = found;
    break;
  }
  if (!best) {
    return NoSolution("fiducial not found: " + first_reason + " (strongest candidate near " +
                      FormatDouble(std::round(first_at.x())) + "," +
                      FormatDouble(std::round(first_at.y())) + ")");
  }
  return *best;
}

}  // namespace vgm
