// `vgm detect`, `vgm render`, `vgm detect-sweep`.
#include "imaging_verbs.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <random>

#include "fmt.h"
#include "vgm/imaging/detect.h"
#include "vgm/imaging/render.h"
#include "vgm/io/csv.h"
#include "vgm/io/dataset.h"
#include "vgm/io/grid.h"
#include "vgm/io/text.h"

namespace vgm::cli {
namespace {

Eigen::Vector3d CamerasMidpoint(const NominalSystem& system) {
  return 0.5 * (system.left.c + system.right.c);
}

// A found plate's error above this is counted, and kept by --refused, as off.
constexpr double kOffPx = 0.1;
// The arm's links as drawn (m), unless a sweep's sun turns and sizes them.
constexpr double kLinkWidth = 0.06, kLinkDepth = 0.05;

// The sun placed so that one of the arm's links shadows between 5 % and 95 % of the plate, its
// elevation in [min, max] (rad) and the plate's seen side lit at an incidence under 84 deg; none
// when 200 tries find no such place. The links are boxes 4-9 cm across along the skeleton's
// segments, the one ending at the plate (its mount, behind it) left out.
std::optional<Sun> AimSunAtPlate(const DhChain& chain, const Eigen::VectorXd& q,
                                 const Eigen::Isometry3d& X_RoverPlate, double elevation_min,
                                 double elevation_max, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Sun sun;
  sun.ambient = 0.2 + 0.25 * unit(rng);
  sun.casters_Rover = ArmLinkBoxes(chain, q, 0, 0);
  for (SolidBox& box : sun.casters_Rover) {  // each turned about its segment, 4-9 cm across
    box.X_RoverBox.linear() =
        box.X_RoverBox.linear() * Eigen::AngleAxisd(2 * M_PI * unit(rng), Eigen::Vector3d::UnitX());
    const double width = 0.04 + 0.05 * unit(rng);
    box.half_extent.tail<2>() = 0.5 * Eigen::Vector2d(width, width * (0.6 + 0.4 * unit(rng)));
  }
  if (sun.casters_Rover.empty()) return std::nullopt;
  const Eigen::Vector3d n = X_RoverPlate.linear().col(2);
  const double side = kFiducialSide;
  for (int attempt = 0; attempt < 200; ++attempt) {
    const SolidBox& box = sun.casters_Rover[size_t(unit(rng) * double(sun.casters_Rover.size())) %
                                            sun.casters_Rover.size()];
    const Eigen::Vector3d on_link =
        box.X_RoverBox * Eigen::Vector3d(box.half_extent.cwiseProduct(Eigen::Vector3d(
                             2 * unit(rng) - 1, 2 * unit(rng) - 1, 2 * unit(rng) - 1)));
    const Eigen::Vector3d on_plate =
        X_RoverPlate *
        Eigen::Vector3d(0.6 * side * (unit(rng) - 0.5), 0.6 * side * (unit(rng) - 0.5), 0);
    sun.to_sun_Rover = (on_link - on_plate).normalized();
    const double elevation = std::asin(-sun.to_sun_Rover.z());  // the rover's z is down
    if (elevation < elevation_min || elevation > elevation_max || n.dot(sun.to_sun_Rover) < 0.1) {
      continue;
    }
    const double fraction = ShadedShare(sun, X_RoverPlate, side);
    if (fraction >= 0.05 && fraction <= 0.95) return sun;
  }
  return std::nullopt;
}

// A 64 x 64 crop of `image` around `centre` (zero outside it), 8-bit, each pixel drawn 2 x 2:
// the view of a refused plate as a person can judge it.
GrayImage EnlargedCrop(const GrayImage& image, const Eigen::Vector2d& centre) {
  constexpr int kSide = 64, kScale = 2;
  GrayImage crop(kSide * kScale, kSide * kScale, 8);
  const int u0 = int(std::lround(centre.x())) - kSide / 2;
  const int v0 = int(std::lround(centre.y())) - kSide / 2;
  for (int v = 0; v < crop.height; ++v) {
    for (int u = 0; u < crop.width; ++u) {
      const int su = u0 + u / kScale, sv = v0 + v / kScale;
      if (su >= 0 && sv >= 0 && su < image.width && sv < image.height) {
        crop.at(u, v) = uint16_t(std::lround(255.0 * image.at(su, sv) / image.FullScale()));
      }
    }
  }
  return crop;
}

// The crops side by side, `columns` to a row, a gap of 4 px between them, in the order of
// refused.csv.
GrayImage ContactSheet(const std::vector<GrayImage>& crops, int columns) {
  const int side = crops.front().width, gap = 4;
  const int rows = (int(crops.size()) + columns - 1) / columns;
  GrayImage sheet(columns * (side + gap), rows * (side + gap), 8);
  for (size_t k = 0; k < crops.size(); ++k) {
    const GrayImage& crop = crops[k];
    const int u0 = int(k % size_t(columns)) * (side + gap),
              v0 = int(k / size_t(columns)) * (side + gap);
    for (int v = 0; v < side; ++v) {
      for (int u = 0; u < side; ++u) {
        sheet.at(u0 + u, v0 + v) = crop.at(u, v);
      }
    }
  }
  return sheet;
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  for (size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  return text;
}

// The reason in a "fiducial not found: REASON (strongest candidate near u,v)" message.
std::string RefusalReason(const std::string& message) {
  std::string reason = message;
  const std::string prefix = "fiducial not found: ";
  if (reason.rfind(prefix, 0) == 0) reason = reason.substr(prefix.size());
  if (const auto at = reason.find(" (strongest"); at != std::string::npos) reason.resize(at);
  // Drop the measured values so that like refusals count together.
  std::string general;
  for (char c : reason) {
    if ((c >= '0' && c <= '9') || c == '.') {
      if (general.empty() || general.back() != '#') general += '#';
    } else {
      general += c;
    }
  }
  return general;
}

struct Distribution {
  double mean = 0, median = 0, p95 = 0, max = 0;
  size_t count = 0;
};

Distribution Describe(std::vector<double> values) {
  Distribution d;
  d.count = values.size();
  if (values.empty()) return d;
  std::sort(values.begin(), values.end());
  for (double v : values) d.mean += v;
  d.mean /= double(values.size());
  d.median = values[values.size() / 2];
  d.p95 = values[std::min(values.size() - 1, size_t(0.95 * double(values.size())))];
  d.max = values.back();
  return d;
}

nlohmann::json ToJson(const Distribution& d) {
  return {
      {"count", d.count}, {"mean", d.mean}, {"median", d.median}, {"p95", d.p95}, {"max", d.max}};
}

}  // namespace

Status Detect(const DetectVerbOptions& options, std::ostream& out, std::ostream& log) {
  VGM_ASSIGN_OR_RETURN(const GrayImage image, ReadPng(options.image_path));
  DetectOptions detect;
  detect.radius_px = options.radius_px;
  if (!options.near.empty()) {
    VGM_ASSIGN_OR_RETURN(const std::vector<double> uv, ParseNumberList("--near", options.near, 2));
    detect.near = Eigen::Vector2d(uv[0], uv[1]);
  }
  auto found = DetectFiducial(image, detect);
  if (!found.ok()) return found.status().WithContext(options.image_path);
  const FiducialDetection& d = found.value();
  out << "u,v,confidence\n"
      << FormatCsvRow(Eigen::Vector3d(d.uv.x(), d.uv.y(), d.confidence).data(), 3);
  log << "vgm detect: " << options.image_path << ": centre to " << Fmt("%.3f", d.uv_sigma_px)
      << " px (one standard error), contrast " << Fmt("%.3f", d.contrast) << " (print "
      << Fmt("%.1f", d.print_contrast) << ":1), noise " << Fmt("%.4f", d.noise) << ", edge blur "
      << Fmt("%.2f", d.edge_sigma_px) << " px, lines " << Fmt("%.1f", d.line_angle * 180 / M_PI)
      << " deg apart, visible " << Fmt("%.0f", 100 * d.visible_fraction) << " %, shadow edge "
      << (d.shadow_edge ? "allowed for" : "none") << "\n";
  return Status::Ok();
}

Status Render(const RenderVerbOptions& options, std::ostream& out) {
  VGM_ASSIGN_OR_RETURN(const NominalSystem system, ReadNominalSystem(options.testbed_dir));
  if (options.camera != "left" && options.camera != "right") {
    return InvalidInput("--camera: '" + options.camera + "' is neither left nor right");
  }
  const CameraModel& camera = options.camera == "left" ? system.left : system.right;
  const DhChain chain(system.arm);
  Eigen::VectorXd q;
  if (options.joints.empty() == options.target.empty()) {
    return InvalidInput("give exactly one of --joints and --target");
  }
  if (!options.joints.empty()) {
    VGM_ASSIGN_OR_RETURN(const std::vector<double> values,
                         ParseNumberList("--joints", options.joints, chain.NumJoints()));
    q = Eigen::Map<const Eigen::VectorXd>(values.data(), Eigen::Index(values.size()));
    VGM_RETURN_IF_ERROR(system.arm.CheckLimits(q).WithContext("--joints"));
  } else {
    VGM_ASSIGN_OR_RETURN(const std::vector<double> p,
                         ParseNumberList("--target", options.target, 3));
    auto solved = SolvePresenting(chain, Eigen::Vector3d(p[0], p[1], p[2]), CamerasMidpoint(system),
                                  chain.MidRange());
    if (!solved.ok()) return solved.status().WithContext("--target");
    q = solved.value();
  }
  RenderOptions render;
  if (options.random_conditions) {
    std::mt19937_64 rng(options.seed);
    render = RandomConditions(rng, {0.0, 0.0, 0.0});
  }
  render.seed = options.seed;
  render.bit_depth = options.bit_depth;
  render.shadow = options.shadow;
  render.occlusion_fraction = options.occlusion;
  render.links_Rover = ArmLinkBoxes(chain, q, kLinkWidth, kLinkDepth);
  VGM_ASSIGN_OR_RETURN(const Rendering rendering,
                       RenderFiducial(camera, PlatePose(chain, q), render));
  if (!rendering.uv_centre) return NoSolution("the plate centre does not project into the camera");
  VGM_RETURN_IF_ERROR(WritePng(options.out_path, rendering.image));
  out << "u,v\n" << FormatCsvRow(rendering.uv_centre->data(), 2);
  return Status::Ok();
}

Status DetectSweep(const DetectSweepOptions& options, std::ostream& out) {
  if (options.poses < 1 || options.blank < 0) {
    return InvalidInput("--poses must be at least 1 and --blank at least 0");
  }
  for (auto [flag, p] : {std::pair{"--shadow", options.shadow_probability},
                         {"--arm-shadow", options.arm_shadow_probability},
                         {"--occlusion", options.occlusion_probability},
                         {"--saturation", options.saturation_probability}}) {
    if (!(p >= 0 && p <= 1)) {
      return InvalidInput(std::string(flag) + " " + FormatDouble(p) +
                          " is not a probability in [0, 1]");
    }
  }
  if (options.bit_depth != 0 && options.bit_depth != 8 && options.bit_depth != 12 &&
      options.bit_depth != 16) {
    return InvalidInput("--bit-depth " + std::to_string(options.bit_depth) +
                        " is not 0, 8, 12 or 16");
  }
  VGM_ASSIGN_OR_RETURN(const std::vector<double> elevation,
                       ParseNumberList("--sun-elevation", options.sun_elevation_deg, 2));
  if (!(elevation[0] >= 0 && elevation[0] <= elevation[1] && elevation[1] <= 90)) {
    return InvalidInput("--sun-elevation " + options.sun_elevation_deg +
                        " is not MIN,MAX with 0 <= MIN <= MAX <= 90 deg");
  }
  VGM_ASSIGN_OR_RETURN(const NominalSystem system, ReadNominalSystem(options.testbed_dir));
  VGM_ASSIGN_OR_RETURN(const std::vector<Eigen::Vector3d> grid,
                       ReadGrid(options.testbed_dir + "/grid.json"));
  Eigen::Vector3d lo = grid.front(), hi = grid.front();
  for (const auto& p : grid) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const DhChain chain(system.arm);
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  using Clock = std::chrono::steady_clock;
  auto ms_since = [](Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  };

  std::ofstream refused_csv;
  if (!options.refused_dir.empty()) {
    std::error_code error;
    std::filesystem::create_directories(options.refused_dir, error);
    refused_csv.open(options.refused_dir + "/refused.csv");
    if (error || !refused_csv) {
      return InvalidInput("--refused " + options.refused_dir + ": cannot write refused.csv there");
    }
    refused_csv << "pose,camera,u,v,reason\n";
  }
  std::vector<GrayImage> refused_crops;
  // A refused plate's (or one found more than kOffPx off) image, its crop and its row.
  auto keep_view = [&](int i, const Rendering& rendering, const std::string& reason) {
    if (options.refused_dir.empty()) return Status::Ok();
    const std::string name = "pose_" + std::to_string(i + 1) + ".png";
    VGM_RETURN_IF_ERROR(WritePng(options.refused_dir + "/" + name, rendering.image));
    refused_crops.push_back(EnlargedCrop(rendering.image, *rendering.uv_centre));
    refused_csv << i + 1 << "," << (i % 2 == 0 ? "left" : "right") << ","
                << FormatDouble(rendering.uv_centre->x()) << ","
                << FormatDouble(rendering.uv_centre->y()) << ",\"" << Replace(reason, "\"", "\"\"")
                << "\"\n";
    return Status::Ok();
  };
  std::vector<double> errors, errors_clear, errors_shadow, errors_occluded, near_ms, full_ms;
  std::map<std::string, int> refusals;
  int refused = 0, shadowed = 0, occluded = 0, arm_shadowed = 0, arm_shadow_missed = 0;
  for (int i = 0; i < options.poses; ++i) {
    const Eigen::Vector3d target =
        lo + (hi - lo).cwiseProduct(Eigen::Vector3d(unit(rng), unit(rng), unit(rng)));
    auto q = SolvePresenting(chain, target, CamerasMidpoint(system), chain.MidRange());
    if (!q.ok()) return q.status().WithContext("sweep pose " + std::to_string(i + 1));
    // The arm's pose, the plate turned to face this camera exactly (the arm may stop short),
    // then tilted about a random axis in its plane by up to 60 degrees.
    const CameraModel& camera = i % 2 == 0 ? system.left : system.right;
    Eigen::Isometry3d X_RoverPlate = PlatePose(chain, q.value());
    X_RoverPlate.linear() = Eigen::Quaterniond::FromTwoVectors(
                                X_RoverPlate.linear().col(2), camera.c - X_RoverPlate.translation())
                                .toRotationMatrix() *
                            X_RoverPlate.linear();
    const double axis_angle = 2 * M_PI * unit(rng), tilt = M_PI / 3 * unit(rng);
    X_RoverPlate.linear() =
        X_RoverPlate.linear() *
        Eigen::AngleAxisd(tilt, Eigen::Vector3d(std::cos(axis_angle), std::sin(axis_angle), 0))
            .toRotationMatrix();
    RenderOptions conditions =
        RandomConditions(rng, {options.shadow_probability, options.occlusion_probability, 0.3});
    conditions.bit_depth = options.bit_depth > 0 ? options.bit_depth : i % 4 < 2 ? 8 : 16;
    // Drawn only when asked for, so that the default sweep's random stream stays as it was.
    if (options.saturation_probability > 0 && unit(rng) < options.saturation_probability) {
      conditions.exposure = 1.2 + 0.8 * unit(rng);
    }
    conditions.links_Rover = ArmLinkBoxes(chain, q.value(), kLinkWidth, kLinkDepth);
    if (options.arm_shadow_probability > 0 && unit(rng) < options.arm_shadow_probability) {
      conditions.sun = AimSunAtPlate(chain, q.value(), X_RoverPlate, elevation[0] * M_PI / 180,
                                     elevation[1] * M_PI / 180, rng);
      arm_shadowed += conditions.sun.has_value();
      arm_shadow_missed += !conditions.sun.has_value();
      if (conditions.sun) conditions.links_Rover = conditions.sun->casters_Rover;
    }
    VGM_ASSIGN_OR_RETURN(const Rendering rendering,
                         RenderFiducial(camera, X_RoverPlate, conditions));
    if (!rendering.uv_centre || !rendering.facing) {
      return Internal("sweep pose " + std::to_string(i + 1) +
                      ": the plate does not face the camera");
    }
    // The prediction is up to 20 px off, uniformly over the disk.
    const double r = 20 * std::sqrt(unit(rng)), a = 2 * M_PI * unit(rng);
    const Eigen::Vector2d near =
        *rendering.uv_centre + r * Eigen::Vector2d(std::cos(a), std::sin(a));
    const auto t0 = Clock::now();
    auto found = DetectFiducial(rendering.image, {near, 40.0});
    near_ms.push_back(ms_since(t0));
    const bool is_occluded = conditions.occlusion_fraction > 0;
    // Each image in one class.
    const bool is_shadowed = !is_occluded && (conditions.shadow || conditions.sun.has_value());
    shadowed += is_shadowed;
    occluded += is_occluded;
    if (!found.ok()) {
      ++refused;
      ++refusals[RefusalReason(found.status().message())];
      VGM_RETURN_IF_ERROR(keep_view(i, rendering, found.status().message()));
      continue;
    }
    const double e = (found.value().uv - *rendering.uv_centre).norm();
    if (e > kOffPx) {
      VGM_RETURN_IF_ERROR(keep_view(i, rendering,
                                    "found " + FormatDouble(e) + " px off (standard error " +
                                        FormatDouble(found.value().uv_sigma_px) + " px)"));
    }
    errors.push_back(e);
    (is_occluded ? errors_occluded : is_shadowed ? errors_shadow : errors_clear).push_back(e);
  }

  if (!options.refused_dir.empty() && !refused_crops.empty()) {
    VGM_RETURN_IF_ERROR(
        WritePng(options.refused_dir + "/sheet.png", ContactSheet(refused_crops, 8)));
  }

  int false_detections = 0;
  for (int i = 0; i < options.blank; ++i) {
    RenderOptions conditions = RandomConditions(rng, {0.0, 0.0, 0.0});
    conditions.rocks = 30;
    conditions.terrain_contrast = 0.2;
    conditions.bit_depth = options.bit_depth > 0 ? options.bit_depth : i % 2 == 0 ? 8 : 16;
    const Eigen::Vector3d reach =
        lo + (hi - lo).cwiseProduct(Eigen::Vector3d(unit(rng), unit(rng), unit(rng)));
    conditions.links_Rover = {BoxAlong(system.arm.base_xyz, reach, kLinkWidth, kLinkDepth)};
    Eigen::Isometry3d X_RoverPlate = Eigen::Isometry3d::Identity();
    X_RoverPlate.translation() = system.left.c - 10.0 * system.left.a;  // behind the cameras
    VGM_ASSIGN_OR_RETURN(
        const Rendering rendering,
        RenderFiducial(i % 2 == 0 ? system.left : system.right, X_RoverPlate, conditions));
    const auto t0 = Clock::now();
    auto found = DetectFiducial(rendering.image, {});
    full_ms.push_back(ms_since(t0));
    false_detections += found.ok();
  }

  const Distribution all = Describe(errors), clear = Describe(errors_clear),
                     shadow = Describe(errors_shadow), occlusion = Describe(errors_occluded);
  const Distribution near_time = Describe(near_ms), full_time = Describe(full_ms);
  out << "vgm detect-sweep: " << options.poses << " poses across " << options.testbed_dir
      << " (tilt 0-60 deg, both cameras, "
      << (options.bit_depth > 0 ? std::to_string(options.bit_depth) : std::string("8 and 16"))
      << " bit, prediction up to 20 px off), seed " << options.seed << "\n";
  out << "condition   images detected  mean_px  median_px  p95_px  max_px\n";
  auto row = [&](const char* name, const Distribution& d, int images) {
    std::string label = name;
    label.resize(10, ' ');
    out << label << Fmt("%7.0f", images) << Fmt("%9.0f", double(d.count)) << Fmt("%9.4f", d.mean)
        << Fmt("%11.4f", d.median) << Fmt("%8.4f", d.p95) << Fmt("%8.4f", d.max) << "\n";
  };
  const int clear_images = options.poses - shadowed - occluded;
  row("all", all, options.poses);
  row("clear", clear, clear_images);
  row("shadow", shadow, shadowed);
  row("occluded", occlusion, occluded);
  if (options.arm_shadow_probability > 0) {
    out << "arm link shadows: " << arm_shadowed << " plates (sun elevation "
        << FormatDouble(elevation[0]) << "-" << FormatDouble(elevation[1]) << " deg); "
        << arm_shadow_missed << " poses where no sun put one across the plate, rendered without\n";
  }
  out << "refused: " << refused << "\n";
  for (const auto& [reason, count] : refusals) out << "  " << count << " x " << reason << "\n";
  out << "images without the fiducial: " << options.blank
      << ", false detections: " << false_detections << "\n";
  out << "detect time (ms, " << system.left.width << "x" << system.left.height
      << "): with --near mean " << Fmt("%.2f", near_time.mean) << " max "
      << Fmt("%.2f", near_time.max) << "; whole image mean " << Fmt("%.2f", full_time.mean)
      << " max " << Fmt("%.2f", full_time.max) << "\n";
  if (!options.json_path.empty()) {
    nlohmann::json j;
    j["poses"] = options.poses;
    j["seed"] = options.seed;
    j["image_size"] = {system.left.width, system.left.height};
    j["error_px"] = {{"all", ToJson(all)},
                     {"clear", ToJson(clear)},
                     {"shadow", ToJson(shadow)},
                     {"occluded", ToJson(occlusion)}};
    // Found within a tenth of a pixel: the share that counts for the science.
    for (const auto& [name, e] : {std::pair<const char*, const std::vector<double>&>{"all", errors},
                                  {"clear", errors_clear},
                                  {"shadow", errors_shadow},
                                  {"occluded", errors_occluded}}) {
      j["error_px"][name]["within_0.1"] =
          std::count_if(e.begin(), e.end(), [](double x) { return x <= kOffPx; });
    }
    j["images"] = {{"clear", clear_images},
                   {"shadow", shadowed},
                   {"occluded", occluded},
                   {"arm_shadow", arm_shadowed},
                   {"arm_shadow_missed", arm_shadow_missed}};
    j["refused"] = refused;
    j["refusals"] = refusals;
    j["blank"] = {{"images", options.blank}, {"false_detections", false_detections}};
    j["detect_ms"] = {{"near", ToJson(near_time)}, {"full", ToJson(full_time)}};
    VGM_RETURN_IF_ERROR(WriteTextFile(options.json_path, j.dump(2) + "\n"));
  }
  return Status::Ok();
}

}  // namespace vgm::cli
