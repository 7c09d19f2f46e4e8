#include "vgm/io/dataset.h"

#include <filesystem>

#include "vgm/camera/model_io.h"
#include "vgm/io/csv.h"
#include "vgm/io/text.h"

namespace vgm {
namespace {

std::vector<std::string> ApproachColumns(int num_joints) {  // a1,...,aN
  std::vector<std::string> columns;
  for (int i = 1; i <= num_joints; ++i) columns.push_back("a" + std::to_string(i));
  return columns;
}

}  // namespace

std::vector<std::string> SampleColumns(int num_joints) {
  std::vector<std::string> columns = JointColumns(num_joints);
  columns.insert(columns.end(), {"ul", "vl", "ur", "vr"});
  return columns;
}

StatusOr<NominalSystem> ReadNominalSystem(const std::string& dir) {
  NominalSystem system;
  VGM_ASSIGN_OR_RETURN(system.left, ReadCameraModel(dir + "/left.cahvore"));
  VGM_ASSIGN_OR_RETURN(system.right, ReadCameraModel(dir + "/right.cahvore"));
  // Samples, targets and renderings are checked against the image: a size-less model cannot be.
  VGM_RETURN_IF_ERROR(RequireImageSize(system.left, dir + "/left.cahvore", "check pixels"));
  VGM_RETURN_IF_ERROR(RequireImageSize(system.right, dir + "/right.cahvore", "check pixels"));
  VGM_ASSIGN_OR_RETURN(system.arm, ReadArmModel(dir + "/arm.json"));
  return system;
}

Status WriteNominalSystem(const NominalSystem& system, const std::string& dir) {
  VGM_RETURN_IF_ERROR(MakeDirectories(dir));
  VGM_RETURN_IF_ERROR(WriteCameraModel(system.left, dir + "/left.cahvore"));
  VGM_RETURN_IF_ERROR(WriteCameraModel(system.right, dir + "/right.cahvore"));
  return WriteTextFile(dir + "/arm.json", FormatArmModel(system.arm));
}

StatusOr<Dataset> ReadDataset(const std::string& dir) {
  Dataset dataset;
  dataset.dir = dir;
  VGM_ASSIGN_OR_RETURN(dataset.nominal, ReadNominalSystem(dir));
  VGM_ASSIGN_OR_RETURN(dataset.train, ReadSamples(dir + "/train.csv", dataset.nominal));
  VGM_ASSIGN_OR_RETURN(dataset.test, ReadSamples(dir + "/test.csv", dataset.nominal));
  return dataset;
}

StatusOr<std::vector<Sample>> ParseSamples(const std::string& text, const std::string& source,
                                           const NominalSystem& system) {
  const int n = system.arm.NumJoints();
  VGM_ASSIGN_OR_RETURN(const CsvTable table, ParseCsv(text, source, SampleColumns(n)));
  std::vector<Sample> samples;
  samples.reserve(table.rows.size());
  for (size_t i = 0; i < table.rows.size(); ++i) {
    const std::vector<double>& row = table.rows[i];
    Sample s;
    s.q = Eigen::Map<const Eigen::VectorXd>(row.data(), n);
    s.uv_left = {row[n], row[n + 1]};
    s.uv_right = {row[n + 2], row[n + 3]};
    const std::string where = table.Where(i, source);
    VGM_RETURN_IF_ERROR(system.arm.CheckLimits(s.q).WithContext(where));
    for (const auto& [uv, camera, side] : {std::tuple{s.uv_left, &system.left, "left"},
                                           std::tuple{s.uv_right, &system.right, "right"}}) {
      if (!camera->ContainsPixel(uv)) {
        return InvalidInput(where + ": " + side + " pixel (" + FormatDouble(uv.x()) + ", " +
                            FormatDouble(uv.y()) + ") is outside the " +
                            std::to_string(camera->width) + "x" + std::to_string(camera->height) +
                            " image");
      }
    }
    samples.push_back(std::move(s));
  }
  return samples;
}

StatusOr<std::vector<Sample>> ReadSamples(const std::string& path, const NominalSystem& system) {
  const auto text = ReadFile(path);
  if (!text) return InvalidInput(path + ": cannot read the sample file");
  VGM_ASSIGN_OR_RETURN(std::vector<Sample> samples, ParseSamples(*text, path, system));
  const std::string approach_path = ApproachPath(path);
  if (std::filesystem::exists(approach_path)) {
    const auto approach = ReadFile(approach_path);
    if (!approach) return InvalidInput(approach_path + ": cannot read the approach file");
    VGM_RETURN_IF_ERROR(ParseApproach(*approach, approach_path, system.arm.NumJoints(), &samples));
  }
  return samples;
}

std::string ApproachPath(const std::string& samples_path) {
  const std::filesystem::path path(samples_path);
  return (path.parent_path() / (path.stem().string() + "_approach.csv")).string();
}

Status ParseApproach(const std::string& text, const std::string& source, int num_joints,
                     std::vector<Sample>* samples) {
  VGM_ASSIGN_OR_RETURN(const CsvTable table, ParseCsv(text, source, ApproachColumns(num_joints)));
  if (table.rows.size() != samples->size()) {
    return InvalidInput(source + ": " + std::to_string(table.rows.size()) + " approach rows for " +
                        std::to_string(samples->size()) +
                        " samples (one row per sample row is required)");
  }
  for (size_t i = 0; i < table.rows.size(); ++i) {
    const std::vector<double>& row = table.rows[i];
    for (int j = 0; j < num_joints; ++j) {
      const double a = row[static_cast<size_t>(j)];
      if (a != -1.0 && a != 0.0 && a != 1.0) {
        return InvalidInput(table.Where(i, source) + ": a" + std::to_string(j + 1) + " is " +
                            FormatDouble(a) + "; an approach is -1, 0 or 1");
      }
    }
    (*samples)[i].approach = Eigen::Map<const Eigen::VectorXd>(row.data(), num_joints);
  }
  return Status::Ok();
}

std::string FormatApproach(const std::vector<Sample>& samples, int num_joints) {
  bool any = false;
  for (const Sample& s : samples) any = any || s.approach.size() > 0;
  if (!any) return "";
  std::string out = FormatCsvHeader(ApproachColumns(num_joints)) + "\n";
  for (const Sample& s : samples) {
    const Eigen::VectorXd a =
        s.approach.size() == num_joints ? s.approach : Eigen::VectorXd::Zero(num_joints);
    out += FormatCsvRow(a.data(), static_cast<size_t>(a.size()));
  }
  return out;
}

Status WriteSamples(const std::string& path, const std::vector<Sample>& samples, int num_joints) {
  VGM_RETURN_IF_ERROR(WriteTextFile(path, FormatSamples(samples, num_joints)));
  const std::string approach = FormatApproach(samples, num_joints);
  if (!approach.empty()) return WriteTextFile(ApproachPath(path), approach);
  // A companion left from an earlier write would be read back with these samples.
  std::error_code error;
  std::filesystem::remove(ApproachPath(path), error);
  if (error) return InvalidInput(ApproachPath(path) + ": cannot remove: " + error.message());
  return Status::Ok();
}

std::string FormatSamples(const std::vector<Sample>& samples, int num_joints) {
  std::string out = FormatCsvHeader(SampleColumns(num_joints)) + "\n";
  for (const Sample& s : samples) {
    std::vector<double> row(s.q.data(), s.q.data() + s.q.size());
    row.insert(row.end(), {s.uv_left.x(), s.uv_left.y(), s.uv_right.x(), s.uv_right.y()});
    out += FormatCsvRow(row.data(), row.size());
  }
  return out;
}

}  // namespace vgm
