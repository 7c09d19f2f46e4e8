#include <Eigen/Core>
#include <istream>
#include <ostream>

#include "verbs.h"
#include "vgm/arm/dh_chain.h"
#include "vgm/camera/model_io.h"
#include "vgm/camera/projection.h"
#include "vgm/io/csv.h"
#include "vgm/io/text.h"
#include "vgm/stereo/triangulate.h"

namespace vgm::cli {
namespace {

constexpr const char* kStdin = "stdin";

Status CheckPixel(const CameraModel& model, const Eigen::Vector2d& uv, const std::string& where,
                  const std::string& which) {
  if (model.ContainsPixel(uv)) return Status::Ok();
  return InvalidInput(where + ": " + which + "pixel (" + FormatDouble(uv.x()) + ", " +
                      FormatDouble(uv.y()) + ") is outside the " + std::to_string(model.width) +
                      "x" + std::to_string(model.height) + " image (u in [-0.5, " +
                      FormatDouble(model.width - 0.5) + "), v in [-0.5, " +
                      FormatDouble(model.height - 0.5) + "))");
}

// The pixel checks need the image size; --allow-outside turns them off, and with them the need.
Status RequireSizeToCheck(const CameraModel& model, const std::string& path, bool allow_outside) {
  if (allow_outside) return Status::Ok();
  return RequireImageSize(model, path, "check pixels (--allow-outside skips the check)");
}

}  // namespace

Status CameraProject(const ProjectOptions& options, std::istream& in, std::ostream& out) {
  VGM_ASSIGN_OR_RETURN(const CameraModel model, ReadCameraModel(options.model_path));
  VGM_RETURN_IF_ERROR(RequireSizeToCheck(model, options.model_path, options.allow_outside));
  VGM_ASSIGN_OR_RETURN(const CsvTable table, ReadCsv(in, kStdin, {"x", "y", "z"}));
  std::string text = FormatCsvHeader({"u", "v"}) + "\n";
  for (size_t i = 0; i < table.rows.size(); ++i) {
    const Eigen::Vector3d p(table.rows[i].data());
    auto uv = ProjectToPixel(model, p);
    if (!uv.ok()) return uv.status().WithContext(table.Where(i, kStdin));
    if (!options.allow_outside && !model.ContainsPixel(*uv)) {
      return NoSolution(table.Where(i, kStdin) + ": point projects to (" + FormatDouble(uv->x()) +
                        ", " + FormatDouble(uv->y()) + "), outside the " +
                        std::to_string(model.width) + "x" + std::to_string(model.height) +
                        " image (--allow-outside writes it anyway)");
    }
    text += FormatCsvRow(uv->data(), 2);
  }
  out << text;
  return Status::Ok();
}

Status CameraUnproject(const UnprojectOptions& options, std::istream& in, std::ostream& out) {
  VGM_ASSIGN_OR_RETURN(const CameraModel model, ReadCameraModel(options.model_path));
  VGM_RETURN_IF_ERROR(RequireSizeToCheck(model, options.model_path, options.allow_outside));
  VGM_ASSIGN_OR_RETURN(const CsvTable table, ReadCsv(in, kStdin, {"u", "v"}));
  std::string text = FormatCsvHeader({"x", "y", "z", "dx", "dy", "dz"}) + "\n";
  for (size_t i = 0; i < table.rows.size(); ++i) {
    const Eigen::Vector2d uv(table.rows[i].data());
    if (!options.allow_outside)
      VGM_RETURN_IF_ERROR(CheckPixel(model, uv, table.Where(i, kStdin), ""));
    auto ray = PixelToRay(model, uv);
    if (!ray.ok()) return ray.status().WithContext(table.Where(i, kStdin));
    const double row[6] = {ray->origin_Rover.x(),    ray->origin_Rover.y(),
                           ray->origin_Rover.z(),    ray->direction_Rover.x(),
                           ray->direction_Rover.y(), ray->direction_Rover.z()};
    text += FormatCsvRow(row, 6);
  }
  out << text;
  return Status::Ok();
}

Status CameraConvert(const std::string& in_path, const std::string& out_path) {
  VGM_ASSIGN_OR_RETURN(const CameraModel model, ReadCameraModel(in_path));
  return WriteCameraModel(model, out_path);
}

Status StereoTriangulate(const TriangulateOptions& options, std::istream& in, std::ostream& out) {
  VGM_ASSIGN_OR_RETURN(const CameraModel left, ReadCameraModel(options.left_path));
  VGM_ASSIGN_OR_RETURN(const CameraModel right, ReadCameraModel(options.right_path));
  VGM_RETURN_IF_ERROR(RequireSizeToCheck(left, options.left_path, options.allow_outside));
  VGM_RETURN_IF_ERROR(RequireSizeToCheck(right, options.right_path, options.allow_outside));
  VGM_ASSIGN_OR_RETURN(const CsvTable table, ReadCsv(in, kStdin, {"ul", "vl", "ur", "vr"}));
  const bool covariance = options.sigma_px.has_value();
  std::vector<std::string> columns = {"x", "y", "z"};
  if (covariance) columns.insert(columns.end(), {"cxx", "cxy", "cxz", "cyy", "cyz", "czz"});
  std::string text = FormatCsvHeader(columns) + "\n";
  for (size_t i = 0; i < table.rows.size(); ++i) {
    const std::string where = table.Where(i, kStdin);
    const Eigen::Vector2d uv_left(table.rows[i][0], table.rows[i][1]);
    const Eigen::Vector2d uv_right(table.rows[i][2], table.rows[i][3]);
    if (!options.allow_outside) {
      VGM_RETURN_IF_ERROR(CheckPixel(left, uv_left, where, "left "));
      VGM_RETURN_IF_ERROR(CheckPixel(right, uv_right, where, "right "));
    }
    auto point = Triangulate(left, right, uv_left, uv_right, options.sigma_px.value_or(0.0));
    if (!point.ok()) return point.status().WithContext(where);
    const Eigen::Matrix3d& c = point->covariance;
    const double row[9] = {point->p_Rover.x(),
                           point->p_Rover.y(),
                           point->p_Rover.z(),
                           c(0, 0),
                           c(0, 1),
                           c(0, 2),
                           c(1, 1),
                           c(1, 2),
                           c(2, 2)};
    text += FormatCsvRow(row, covariance ? 9 : 3);
  }
  out << text;
  return Status::Ok();
}

Status ArmFk(const std::string& arm_path, std::istream& in, std::ostream& out) {
  VGM_ASSIGN_OR_RETURN(ArmModel arm, ReadArmModel(arm_path));
  const DhChain chain(std::move(arm));
  VGM_ASSIGN_OR_RETURN(const CsvTable table, ReadCsv(in, kStdin, JointColumns(chain.NumJoints())));
  std::string text = FormatCsvHeader({"x", "y", "z"}) + "\n";
  for (size_t i = 0; i < table.rows.size(); ++i) {
    const Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(
        table.rows[i].data(), static_cast<Eigen::Index>(table.rows[i].size()));
    VGM_RETURN_IF_ERROR(chain.model().CheckLimits(q).WithContext(table.Where(i, kStdin)));
    const Eigen::Vector3d p = chain.ToolPosition(q);
    text += FormatCsvRow(p.data(), 3);
  }
  out << text;
  return Status::Ok();
}

Status ArmIk(const IkOptions& options, std::istream& in, std::ostream& out) {
  VGM_ASSIGN_OR_RETURN(ArmModel arm, ReadArmModel(options.arm_path));
  const DhChain chain(std::move(arm));
  Eigen::VectorXd q_reference = chain.MidRange();
  if (!options.reference.empty()) {
    VGM_ASSIGN_OR_RETURN(const std::vector<double> q,
                         ParseNumberList("--reference", options.reference, chain.NumJoints()));
    q_reference = Eigen::Map<const Eigen::VectorXd>(q.data(), Eigen::Index(q.size()));
  }
  VGM_ASSIGN_OR_RETURN(const CsvTable table, ReadCsv(in, kStdin, {"x", "y", "z"}));
  std::string text = FormatCsvHeader(JointColumns(chain.NumJoints())) + "\n";
  for (size_t i = 0; i < table.rows.size(); ++i) {
    const Eigen::Vector3d p(table.rows[i].data());
    auto solution = chain.SolvePosition(p, q_reference);
    if (!solution.ok()) return solution.status().WithContext(table.Where(i, kStdin));
    text += FormatCsvRow(solution->q.data(), static_cast<size_t>(solution->q.size()));
  }
  out << text;
  return Status::Ok();
}

}  // namespace vgm::cli
