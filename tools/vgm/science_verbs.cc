// `vgm simulate`, `vgm fit`, `vgm propose`, `vgm evaluate` (docs/interfaces.md §4-5).
#include "science_verbs.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <ostream>

#include "fmt.h"
#include "vgm/camera/model_io.h"
#include "vgm/io/csv.h"
#include "vgm/io/grid.h"
#include "vgm/io/text.h"
#include "vgm/sim/collect.h"
#include "vgm/sim/evaluate.h"

namespace vgm::cli {
namespace {

constexpr double kViewMarginPx = 20.0;  // the testbed README's margin for the grid

std::string FormatPoints(const std::vector<Eigen::Vector3d>& points) {
  std::string out = "x,y,z\n";
  for (const auto& p : points) out += FormatCsvRow(p.data(), 3);
  return out;
}

}  // namespace

Status Simulate(const SimulateOptions& options, std::ostream& out) {
  VGM_ASSIGN_OR_RETURN(const NominalSystem nominal, ReadNominalSystem(options.testbed_dir));
  VGM_ASSIGN_OR_RETURN(const std::vector<Eigen::Vector3d> grid,
                       ReadGrid(options.testbed_dir + "/grid.json"));
  const StatusOr<ErrorSources> parsed_sources = ErrorSources::Parse(options.errors);
  if (!parsed_sources.ok()) return parsed_sources.status().WithContext("--errors");
  const StatusOr<ErrorForms> parsed_forms = ErrorForms::Parse(options.forms);
  if (!parsed_forms.ok()) return parsed_forms.status().WithContext("--forms");
  const ErrorSources& sources = *parsed_sources;
  const ErrorForms& forms = *parsed_forms;
  const SimulatedTruth truth = SimulatedTruth::Draw(nominal, sources, options.seed, forms);
  ImagingOptions imaging;
  imaging.image_dir = options.out_dir + "/images";
  std::vector<double> sun_deg;  // azimuth, elevation
  if (!options.sun_deg.empty()) {
    if (!options.images) return InvalidInput("--sun is for --images");
    VGM_ASSIGN_OR_RETURN(sun_deg, ParseNumberList("--sun", options.sun_deg, 2));
    if (!(sun_deg[1] > 0 && sun_deg[1] <= 90)) {
      return InvalidInput("--sun " + options.sun_deg +
                          " is not AZIMUTH,ELEVATION with 0 < ELEVATION <= 90 deg");
    }
    const double az = sun_deg[0] * M_PI / 180, el = sun_deg[1] * M_PI / 180;
    imaging.sun.emplace();
    imaging.leave_out_refused = true;
    imaging.sun->to_sun_Rover =  // the rover's z is down
        Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), -std::sin(el));
  }
  auto collected =
      CollectGrid(truth, grid, options.seed, kViewMarginPx, options.images ? &imaging : nullptr);
  if (!collected.ok()) return collected.status().WithContext(options.testbed_dir + "/grid.json");
  const Collection& c = *collected;

  const std::string& dir = options.out_dir;
  VGM_RETURN_IF_ERROR(WriteNominalSystem(nominal, dir));
  const int n = nominal.arm.NumJoints();
  VGM_RETURN_IF_ERROR(WriteSamples(dir + "/train.csv", c.train, n));
  VGM_RETURN_IF_ERROR(WriteSamples(dir + "/test.csv", c.test, n));
  VGM_RETURN_IF_ERROR(truth.Write(dir + "/truth"));
  VGM_RETURN_IF_ERROR(
      WriteTextFile(dir + "/truth/train_truth.csv", FormatPoints(c.train_p_true_Rover)));
  VGM_RETURN_IF_ERROR(
      WriteTextFile(dir + "/truth/test_truth.csv", FormatPoints(c.test_p_true_Rover)));
  nlohmann::json split;
  split["seed"] = options.seed;
  split["errors"] = sources.ToString();
  split["forms"] = forms.ToString();
  split["excluded_grid_index"] = c.excluded;
  split["grid_index_train"] = c.train_grid_index;
  split["grid_index_test"] = c.test_grid_index;
  const bool left_out = imaging.leave_out_refused || !c.refused.empty();
  if (left_out) {
    std::vector<size_t> refused;
    for (const auto& r : c.refused) refused.push_back(r.first);
    split["grid_index_refused"] = refused;
  }
  VGM_RETURN_IF_ERROR(WriteTextFile(dir + "/truth/split.json", split.dump(2) + "\n"));
  out << "vgm simulate: " << c.train.size() << " training and " << c.test.size()
      << " test samples (grid target " << c.excluded + 1
      << " excluded), errors: " << sources.ToString() << ", forms: " << forms.ToString()
      << ", seed " << options.seed << " -> " << dir << "\n";
  if (options.images) {
    std::vector<double> e = c.detection_error_px;
    // The worst detection's image, for whoever looks at it: left then right per imaged target.
    std::string worst_image;
    if (!e.empty()) {
      const size_t at = size_t(std::max_element(e.begin(), e.end()) - e.begin());
      char name[48];
      std::snprintf(name, sizeof(name), "grid_%03zu_%s.png", c.detection_grid_index[at / 2] + 1,
                    at % 2 == 0 ? "left" : "right");
      worst_image = name;
    }
    std::sort(e.begin(), e.end());
    double mean = 0;
    for (double x : e) mean += x;
    mean /= double(std::max<size_t>(1, e.size()));
    nlohmann::json imaged;
    imaged["images"] = e.size();
    imaged["retakes"] = c.retakes;
    if (imaging.sun) {
      imaged["sun_deg"] = sun_deg;
      imaged["link_shadowed"] = c.link_shadowed;
    }
    if (left_out) {
      nlohmann::json refused = nlohmann::json::array();
      for (const auto& [index, reason] : c.refused) {
        refused.push_back({{"grid_index", index}, {"reason", reason}});
      }
      imaged["refused"] = refused;
    }
    imaged["detection_error_px"] = {
        {"mean", mean}, {"max", e.empty() ? 0.0 : e.back()}, {"max_image", worst_image}};
    VGM_RETURN_IF_ERROR(WriteTextFile(dir + "/truth/imaging.json", imaged.dump(2) + "\n"));
    out << "vgm simulate: " << e.size() << " images rendered and detected -> " << dir << "/images, "
        << c.retakes << " retaken"
        << (left_out
                ? ", " + std::to_string(c.refused.size()) + " targets left out, every take refused"
                : std::string())
        << (imaging.sun
                ? ", " + std::to_string(c.link_shadowed) + " with a link's shadow across the plate"
                : std::string())
        << ", detection error mean " << Fmt("%.4f", mean) << " px, max "
        << Fmt("%.4f", e.empty() ? 0.0 : e.back()) << " px\n";
  }
  return Status::Ok();
}

Status Fit(const FitVerbOptions& options, std::ostream& out) {
  VGM_ASSIGN_OR_RETURN(const Dataset dataset, ReadDataset(options.dataset_dir));
  std::vector<Sample> train = dataset.train;
  if (!options.train_path.empty()) {
    VGM_ASSIGN_OR_RETURN(train, ReadSamples(options.train_path, dataset.nominal));
  }
  VGM_ASSIGN_OR_RETURN(std::unique_ptr<VgmAlgorithm> algorithm, MakeAlgorithm(options.algorithm));
  VGM_RETURN_IF_ERROR(algorithm->Fit(dataset.nominal, train, FitOptions{}));
  VGM_RETURN_IF_ERROR(algorithm->Save(options.out_dir));
  // The training samples travel with the model: propose resolves redundancy toward them.
  VGM_RETURN_IF_ERROR(
      WriteSamples(options.out_dir + "/train.csv", train, dataset.nominal.arm.NumJoints()));
  const FitReport& r = algorithm->report();
  out << "vgm fit: " << r.algorithm << " on " << r.sample_count << " samples, residual "
      << Fmt("%.3f", r.residual_before) << " -> " << Fmt("%.3f", r.residual_after) << " "
      << r.residual_unit << ", " << r.downweighted.size() << " down-weighted -> " << options.out_dir
      << "\n";
  return Status::Ok();
}

Status Propose(const ProposeOptions& options, std::istream& in, std::ostream& out) {
  VGM_ASSIGN_OR_RETURN(const NominalSystem nominal, ReadNominalSystem(options.dataset_dir));
  const std::string fit_path = options.model_dir + "/fit.json";
  const auto fit_text = ReadFile(fit_path);
  if (!fit_text) return InvalidInput(fit_path + ": cannot read (run vgm fit first)");
  std::string name;
  try {
    name = nlohmann::json::parse(*fit_text).at("algorithm").get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    return InvalidInput(fit_path + ": field 'algorithm': " + e.what());
  }
  VGM_ASSIGN_OR_RETURN(const std::vector<Sample> train,
                       ReadSamples(options.model_dir + "/train.csv", nominal));
  // Refitting from the saved samples reproduces the saved model exactly (the fits are
  // deterministic); it keeps one code path for the pipeline.
  VGM_ASSIGN_OR_RETURN(std::unique_ptr<VgmAlgorithm> algorithm, MakeAlgorithm(name));
  VGM_RETURN_IF_ERROR(algorithm->Fit(nominal, train, FitOptions{}));
  std::vector<Sample> online;
  if (!options.online_path.empty()) {
    VGM_ASSIGN_OR_RETURN(online, ReadSamples(options.online_path, nominal));
  }
  VGM_ASSIGN_OR_RETURN(const CsvTable table, ReadCsv(in, "stdin", {"ul", "vl", "ur", "vr"}));
  std::vector<std::string> columns = JointColumns(nominal.arm.NumJoints());
  if (options.with_prediction) columns.push_back("predicted_residual_mm");
  std::string text = FormatCsvHeader(columns) + "\n";
  for (size_t i = 0; i < table.rows.size(); ++i) {
    const auto& row = table.rows[i];
    auto proposal = algorithm->ProposeOnline({row[0], row[1]}, {row[2], row[3]}, online);
    if (!proposal.ok()) return proposal.status().WithContext(table.Where(i, "stdin"));
    std::vector<double> values(proposal->q.data(), proposal->q.data() + proposal->q.size());
    if (options.with_prediction) values.push_back(proposal->predicted_residual_mm);
    text += FormatCsvRow(values.data(), values.size());
  }
  out << text;
  return Status::Ok();
}

namespace {

Status EvaluateOnlineStudy(const Dataset& dataset, const std::optional<DatasetTruth>& truth,
                           const EvaluateOptions& evaluate, const EvaluateVerbOptions& options,
                           std::ostream& out) {
  if (!truth) {
    return InvalidInput(dataset.dir +
                        ": --online executes each step on the simulated truth; "
                        "this data set has no truth/ folder");
  }
  OnlineOptions online;
  online.sizes = evaluate.sizes;
  online.seed = evaluate.seed;
  online.targets = options.targets;
  if (!options.algorithms.empty()) online.algorithms = evaluate.algorithms;
  VGM_ASSIGN_OR_RETURN(const OnlineEvaluation result, EvaluateOnline(dataset, *truth, online));
  out << "vgm evaluate --online: " << dataset.dir << ", " << online.targets
      << " targets, true residual (mm) per step; step 1 is the static proposal\n\n";
  out << "algorithm    size";
  for (int it = 1; it <= online.iterations; ++it) out << "    step " << it;
  out << "\n";
  nlohmann::json json;
  for (const std::string& name : online.algorithms) {
    for (const OnlineTrace& trace : result.traces.at(name)) {
      char head[64];
      std::snprintf(head, sizeof(head), "%-11s %5d", name.c_str(), trace.size);
      out << head;
      const std::vector<double> means = trace.MeanPerIteration();
      for (double m : means) out << Fmt("%10.3f", m);
      out << "\n";
      json["online"][name][std::to_string(trace.size)] = {
          {"mean_true_mm", means}, {"true_mm", trace.true_mm}, {"target_rows", trace.target_rows}};
    }
  }
  out << "floor (oracle)   ";
  const std::vector<double> floor = result.oracle.MeanPerIteration();
  for (double m : floor) out << Fmt("%10.3f", m);
  out << "\n";
  json["oracle"] = {{"mean_true_mm", floor},
                    {"true_mm", result.oracle.true_mm},
                    {"target_rows", result.oracle.target_rows}};
  if (!options.json_path.empty())
    VGM_RETURN_IF_ERROR(WriteTextFile(options.json_path, json.dump(2) + "\n"));
  return Status::Ok();
}

}  // namespace

Status Evaluate(const EvaluateVerbOptions& options, std::ostream& out) {
  VGM_ASSIGN_OR_RETURN(const Dataset dataset, ReadDataset(options.dataset_dir));
  VGM_ASSIGN_OR_RETURN(const std::optional<DatasetTruth> truth,
                       ReadDatasetTruth(options.dataset_dir, dataset.test.size()));
  EvaluateOptions evaluate;
  evaluate.seed = options.seed;
  if (!options.sizes.empty()) {
    evaluate.sizes.clear();
    for (auto token : Split(options.sizes, ',')) {
      const auto size = ParseInteger(token);
      if (!size) return InvalidInput("--sizes: '" + std::string(token) + "' is not an integer");
      evaluate.sizes.push_back(static_cast<int>(*size));
    }
  }
  if (!options.algorithms.empty()) {
    evaluate.algorithms.clear();
    for (auto token : Split(options.algorithms, ',')) evaluate.algorithms.emplace_back(Trim(token));
  }
  if (options.online) return EvaluateOnlineStudy(dataset, truth, evaluate, options, out);
  VGM_ASSIGN_OR_RETURN(const Evaluation evaluation,
                       EvaluateStatic(dataset, truth ? &*truth : nullptr, evaluate));

  out << "vgm evaluate: " << dataset.dir << " (" << dataset.train.size() << " train, "
      << dataset.test.size() << " test" << (truth ? ", simulated truth" : "") << ")\n\n";
  out << "algorithm  size   workspace mm (mean +- std)   camera px   true mm (mean +- std)   fit "
         "ms  failed  predicted mm\n";
  nlohmann::json json;
  for (const std::string& name : evaluate.algorithms) {
    for (const Score& s : evaluation.scores.at(name)) {
      if (!s.fit_error.empty()) {
        char head[64];
        std::snprintf(head, sizeof(head), "%-9s %5d   fit refused: ", name.c_str(), s.size);
        out << head << s.fit_error << "\n";
        json["algorithms"][name][std::to_string(s.size)] = {{"fit_error", s.fit_error}};
        continue;
      }
      char line[256];
      std::snprintf(
          line, sizeof(line), "%-9s %5d   %10.3f +- %-10.3f   %9.3f   %s   %7.2f  %6d  %12.3f\n",
          name.c_str(), s.size, s.mean_mm, s.std_mm, s.camera_px,
          s.true_mean_mm
              ? (Fmt("%8.3f", *s.true_mean_mm) + " +- " + Fmt("%-8.3f", *s.true_std_mm)).c_str()
              : "          n/a          ",
          s.fit_ms, s.failed, s.predicted_rms_mm);
      out << line;
      nlohmann::json entry = {{"mean_mm", s.mean_mm},
                              {"std_mm", s.std_mm},
                              {"camera_px", s.camera_px},
                              {"targets", s.targets},
                              {"failed", s.failed},
                              {"fit_ms", s.fit_ms},
                              {"predicted_rms_mm", s.predicted_rms_mm}};
      if (s.true_mean_mm) {
        entry["true_mean_mm"] = *s.true_mean_mm;
        entry["true_std_mm"] = *s.true_std_mm;
        entry["predicted_mm"] = s.predicted_mm;  // per test row, with its true miss
        entry["true_mm"] = s.each_true_mm;
      }
      json["algorithms"][name][std::to_string(s.size)] = entry;
    }
  }
  if (evaluation.oracle) {
    const Score& s = *evaluation.oracle;
    out << "\noracle (true models; the floor that detection noise leaves): workspace "
        << Fmt("%.3f", s.mean_mm) << " +- " << Fmt("%.3f", s.std_mm) << " mm, true "
        << Fmt("%.3f", *s.true_mean_mm) << " +- " << Fmt("%.3f", *s.true_std_mm) << " mm\n";
    json["oracle"] = {{"mean_mm", s.mean_mm},
                      {"std_mm", s.std_mm},
                      {"camera_px", s.camera_px},
                      {"true_mean_mm", *s.true_mean_mm},
                      {"true_std_mm", *s.true_std_mm}};
  }
  if (!options.json_path.empty())
    VGM_RETURN_IF_ERROR(WriteTextFile(options.json_path, json.dump(2) + "\n"));
  return Status::Ok();
}

}  // namespace vgm::cli
