#include "vgm/stereo/stereo_outliers.h"

#include <algorithm>
#include <cmath>

#include "vgm/camera/projection.h"
#include "vgm/common/statistics.h"
#include "vgm/io/text.h"
#include "vgm/stereo/triangulate.h"

namespace vgm {
namespace {

// How far beyond the median, in robust sigmas, a pair's disagreement may lie; the sigma is at
// least what the detector vouches for a centre (0.05 px, one standard error).
constexpr double kStereoOutlierSigmas = 10.0;
constexpr double kStereoSigmaFloorPx = 0.05;

// The larger of the two reprojection distances of the pair's triangulated point (px).
StatusOr<double> StereoDisagreementPx(const NominalSystem& nominal, const Sample& sample) {
  auto point = Triangulate(nominal.left, nominal.right, sample.uv_left, sample.uv_right, 0.0);
  if (!point.ok()) return point.status();
  auto left = ProjectToPixel(nominal.left, point->p_Rover);
  if (!left.ok()) return left.status();
  auto right = ProjectToPixel(nominal.right, point->p_Rover);
  if (!right.ok()) return right.status();
  return std::max((*left - sample.uv_left).norm(), (*right - sample.uv_right).norm());
}

}  // namespace

StatusOr<std::vector<std::pair<size_t, std::string>>> StereoOutliers(
    const NominalSystem& nominal, const std::vector<Sample>& samples) {
  std::vector<double> disagreement;
  for (size_t i = 0; i < samples.size(); ++i) {
    auto px = StereoDisagreementPx(nominal, samples[i]);
    if (!px.ok()) return px.status().WithContext("sample " + std::to_string(i + 1));
    disagreement.push_back(*px);
  }
  std::vector<std::pair<size_t, std::string>> out;
  if (disagreement.size() < 3) return out;
  const double median = Median(disagreement);
  const double sigma = std::max(MadSigma(disagreement), kStereoSigmaFloorPx);
  for (size_t i = 0; i < disagreement.size(); ++i) {
    if (disagreement[i] <= median + kStereoOutlierSigmas * sigma) continue;
    out.emplace_back(i, "the two views disagree: the nominal stereo models reproject their point " +
                            FormatDouble(std::round(100 * disagreement[i]) / 100) +
                            " px from a detection, where the median is " +
                            FormatDouble(std::round(100 * median) / 100) + " px (robust sigma " +
                            FormatDouble(std::round(1000 * sigma) / 1000) + " px, limit " +
                            FormatDouble(kStereoOutlierSigmas) + " sigmas): one view read falsely");
  }
  return out;
}

}  // namespace vgm
