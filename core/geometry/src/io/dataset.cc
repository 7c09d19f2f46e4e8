#include "vgm/io/dataset.h"

#include "vgm/camera/model_io.h"
#include "vgm/io/csv.h"
#include "vgm/io/text.h"

namespace vgm {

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
  return ParseSamples(*text, path, system);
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
