#include "vgm/camera/model_io.h"

#include <Eigen/Geometry>
#include <cmath>
#include <map>
#include <optional>
#include <string_view>

#include "vgm/io/text.h"

namespace vgm {
namespace {

struct Entry {
  int line = 0;
  std::string value;
};

// A parse in progress: the known keys seen, each with its line.
class ModelParser {
 public:
  explicit ModelParser(std::string source) : source_(std::move(source)) {}

  Status Scan(const std::string& text) {
    const auto lines = Split(text, '\n');
    int line_number = 0;
    bool in_numeric_block = false;  // JPL's covariance rows follow "S =" without a key
    for (std::string_view line : lines) {
      ++line_number;
      if (const size_t hash = line.find('#'); hash != std::string_view::npos) {
        line = line.substr(0, hash);
      }
      line = Trim(line);
      if (line.empty()) continue;
      const size_t equals = line.find('=');
      if (equals == std::string_view::npos) {
        if (in_numeric_block && AllNumbers(line)) continue;
        return InvalidInput(Where(line_number) + ": expected 'KEY = values', got '" +
                            std::string(line) + "'");
      }
      const std::string key(Trim(line.substr(0, equals)));
      const std::string value(Trim(line.substr(equals + 1)));
      if (key.empty()) return InvalidInput(Where(line_number) + ": missing key before '='");
      in_numeric_block = key == "S" || key.rfind("S ", 0) == 0;
      if (!IsKnown(key)) continue;  // Hs, Hc, Vs, Vc, Theta, S, VALID_INTRINSICS_REGION, ...
      if (auto it = entries_.find(key); it != entries_.end()) {
        return InvalidInput(Where(line_number) + ": key '" + key + "' given twice (first at line " +
                            std::to_string(it->second.line) + ")");
      }
      entries_[key] = Entry{line_number, value};
    }
    last_line_ = line_number;
    return Status::Ok();
  }

  bool Has(const std::string& key) const { return entries_.count(key) != 0; }

  StatusOr<Eigen::Vector3d> Vector(const std::string& key) const {
    auto it = entries_.find(key);
    if (it == entries_.end()) {
      return InvalidInput(source_ + ": missing key '" + key + "' (read " +
                          std::to_string(last_line_) + " lines)");
    }
    const auto tokens = SplitWhitespace(it->second.value);
    if (tokens.size() != 3) {
      return InvalidInput(Where(it->second.line) + ": key '" + key + "': expected 3 numbers, got " +
                          std::to_string(tokens.size()));
    }
    Eigen::Vector3d out;
    for (int i = 0; i < 3; ++i) {
      VGM_ASSIGN_OR_RETURN(out[i], Number(key, it->second.line, tokens[i]));
    }
    return out;
  }

  StatusOr<Eigen::Vector3d> UnitVector(const std::string& key) const {
    VGM_ASSIGN_OR_RETURN(Eigen::Vector3d out, Vector(key));
    const double norm = out.norm();
    if (!(std::abs(norm - 1.0) <= 1e-6)) {
      return InvalidInput(Where(entries_.at(key).line) + ": key '" + key +
                          "': not a unit vector (length " + FormatDouble(norm) +
                          ", allowed 1 +- 1e-6)");
    }
    // Files print unit vectors to ~10 digits; cmod would use the rounded vector, whose
    // residual non-unit length (1e-11) breaks O's orthogonal split for points near the axis.
    // Already unit to rounding: keep it bit for bit, so that a written model reads back equal.
    if (std::abs(norm - 1.0) <= 1e-15) return out;
    return Eigen::Vector3d(out / norm);
  }

  StatusOr<double> Number(const std::string& key, int line, std::string_view token) const {
    const auto value = ParseDouble(token);
    if (!value) {
      return InvalidInput(Where(line) + ": key '" + key + "': '" + std::string(token) +
                          "' is not a number");
    }
    if (!std::isfinite(*value)) {
      return InvalidInput(Where(line) + ": key '" + key + "': '" + std::string(token) +
                          "' is not finite");
    }
    return *value;
  }

  const Entry& Get(const std::string& key) const { return entries_.at(key); }
  std::string Where(int line) const { return source_ + ":" + std::to_string(line); }
  const std::string& source() const { return source_; }

 private:
  static bool IsKnown(const std::string& key) {
    static const char* kKeys[] = {"Dimensions", "Model", "C", "A", "H", "V",
                                  "O",          "R",     "E", "T", "P"};
    for (const char* k : kKeys) {
      if (key == k) return true;
    }
    return false;
  }
  static bool AllNumbers(std::string_view line) {
    for (auto token : SplitWhitespace(line)) {
      if (!ParseDouble(token)) return false;
    }
    return true;
  }

  std::string source_;
  std::map<std::string, Entry> entries_;
  int last_line_ = 0;
};

// The kind (and CAHVORE type and linearity) from the Model line, "CAHVORE3,0.375 = general".
Status ParseModelLine(const ModelParser& parser, CameraModel* model) {
  const Entry& entry = parser.Get("Model");
  const std::string where = parser.Where(entry.line) + ": key 'Model': ";
  std::string_view name = Trim(std::string_view(entry.value).substr(0, entry.value.find('=')));
  if (name == "CAHV") {
    model->kind = CameraModelKind::kCahv;
    return Status::Ok();
  }
  if (name == "CAHVOR") {
    model->kind = CameraModelKind::kCahvor;
    return Status::Ok();
  }
  if (name.rfind("CAHVORE", 0) == 0) {
    const auto parts = Split(name.substr(7), ',');
    const auto type = ParseInteger(parts[0]);
    if (!type || *type < 1 || *type > 3 || parts.size() > 2) {
      return InvalidInput(where + "expected CAHVORE1, CAHVORE2 or CAHVORE3,<linearity>, got '" +
                          std::string(name) + "'");
    }
    model->kind = CameraModelKind::kCahvore;
    model->cahvore_type = static_cast<CahvoreType>(*type);
    if (model->cahvore_type == CahvoreType::kGeneral) {
      if (parts.size() != 2) return InvalidInput(where + "CAHVORE3 needs a linearity: CAHVORE3,L");
      const auto linearity = ParseDouble(parts[1]);
      if (!linearity || !std::isfinite(*linearity)) {
        return InvalidInput(where + "linearity '" + std::string(parts[1]) +
                            "' is not a finite number");
      }
      model->linearity = *linearity;
    } else {
      model->linearity = model->cahvore_type == CahvoreType::kPerspective ? 1.0 : 0.0;
    }
    return Status::Ok();
  }
  return InvalidInput(where + "unknown model '" + std::string(name) +
                      "' (expected CAHV, CAHVOR or CAHVOREn)");
}

// The older CAHVORE spelling: T = 1|2|3 and P = linearity.
Status ParseTypeKeys(const ModelParser& parser, CameraModel* model) {
  const Entry& t_entry = parser.Get("T");
  const auto type = ParseInteger(t_entry.value);
  if (!type || *type < 1 || *type > 3) {
    return InvalidInput(parser.Where(t_entry.line) + ": key 'T': expected 1, 2 or 3, got '" +
                        t_entry.value + "'");
  }
  CameraModel from_t = *model;
  from_t.kind = CameraModelKind::kCahvore;
  from_t.cahvore_type = static_cast<CahvoreType>(*type);
  from_t.linearity = *type == 1 ? 1.0 : 0.0;
  if (*type == 3) {
    if (!parser.Has("P")) {
      return InvalidInput(parser.Where(t_entry.line) + ": key 'T' = 3 (general) needs key 'P'");
    }
    const Entry& p_entry = parser.Get("P");
    VGM_ASSIGN_OR_RETURN(from_t.linearity, parser.Number("P", p_entry.line, p_entry.value));
  }
  if (parser.Has("Model")) {
    if (model->kind != CameraModelKind::kCahvore || model->cahvore_type != from_t.cahvore_type ||
        model->linearity != from_t.linearity) {
      return InvalidInput(parser.Where(t_entry.line) +
                          ": keys 'T'/'P' disagree with the Model line at line " +
                          std::to_string(parser.Get("Model").line));
    }
  }
  *model = from_t;
  return Status::Ok();
}

}  // namespace

StatusOr<CameraModel> ParseCameraModel(const std::string& text, const std::string& source) {
  ModelParser parser(source);
  VGM_RETURN_IF_ERROR(parser.Scan(text));
  CameraModel model;

  if (parser.Has("Dimensions")) {
    const Entry& entry = parser.Get("Dimensions");
    const auto tokens = SplitWhitespace(entry.value);
    std::optional<long> w = tokens.size() == 2 ? ParseInteger(tokens[0]) : std::nullopt;
    std::optional<long> h = tokens.size() == 2 ? ParseInteger(tokens[1]) : std::nullopt;
    if (!w || !h || *w <= 0 || *h <= 0 || *w > 1000000 || *h > 1000000) {
      return InvalidInput(parser.Where(entry.line) +
                          ": key 'Dimensions': expected two positive integers (width height), "
                          "got '" +
                          entry.value + "'");
    }
    model.width = static_cast<int>(*w);
    model.height = static_cast<int>(*h);
  }

  if (parser.Has("Model")) {
    VGM_RETURN_IF_ERROR(ParseModelLine(parser, &model));
  } else if (parser.Has("T")) {
    model.kind = CameraModelKind::kCahvore;
  } else if (parser.Has("E")) {
    return InvalidInput(source + ": key 'E' without a model type (a Model line, or T = 1|2|3)");
  } else if (parser.Has("R") || parser.Has("O")) {
    model.kind = CameraModelKind::kCahvor;
  } else {
    model.kind = CameraModelKind::kCahv;
  }
  if (parser.Has("T")) {
    VGM_RETURN_IF_ERROR(ParseTypeKeys(parser, &model));
  } else if (parser.Has("P")) {
    return InvalidInput(parser.Where(parser.Get("P").line) + ": key 'P' without key 'T'");
  }

  VGM_ASSIGN_OR_RETURN(model.c, parser.Vector("C"));
  VGM_ASSIGN_OR_RETURN(model.a, parser.UnitVector("A"));
  VGM_ASSIGN_OR_RETURN(model.h, parser.Vector("H"));
  VGM_ASSIGN_OR_RETURN(model.v, parser.Vector("V"));

  // The keys a kind needs, and the ones it must not have (they would be silently unused).
  const bool needs_or = model.kind != CameraModelKind::kCahv;
  const bool needs_e = model.kind == CameraModelKind::kCahvore;
  const std::string kind = KindName(model);
  for (const char* key : {"O", "R", "E"}) {
    const bool needed = std::string(key) == "E" ? needs_e : needs_or;
    if (!needed && parser.Has(key)) {
      return InvalidInput(parser.Where(parser.Get(key).line) + ": key '" + key +
                          "' is not part of a " + kind + " model");
    }
  }
  if (needs_or) {
    VGM_ASSIGN_OR_RETURN(model.o, parser.UnitVector("O"));
    VGM_ASSIGN_OR_RETURN(model.r, parser.Vector("R"));
  }
  if (needs_e) {
    VGM_ASSIGN_OR_RETURN(model.e, parser.Vector("E"));
  }

  // A degenerate H/V/A has no projection at all: refuse it here rather than fail on every pixel.
  if (!(std::abs(model.a.dot(model.v.cross(model.h))) > 1e-12)) {
    return InvalidInput(source + ": A, H and V are degenerate (A . (V x H) = 0)");
  }
  return model;
}

StatusOr<CameraModel> ReadCameraModel(const std::string& path) {
  const auto text = ReadFile(path);
  if (!text) return InvalidInput(path + ": cannot read the camera model file");
  return ParseCameraModel(*text, path);
}

Status RequireImageSize(const CameraModel& model, const std::string& source,
                        const std::string& use) {
  if (model.HasImageSize()) return Status::Ok();
  return InvalidInput(source + ": no 'Dimensions' line: the image size is needed to " + use);
}

std::string FormatCameraModel(const CameraModel& model) {
  auto vec = [](const char* key, const Eigen::Vector3d& x) {
    return std::string(key) + " = " + FormatDouble(x[0]) + " " + FormatDouble(x[1]) + " " +
           FormatDouble(x[2]) + "\n";
  };
  std::string out;
  if (model.HasImageSize()) {
    out +=
        "Dimensions = " + std::to_string(model.width) + " " + std::to_string(model.height) + "\n";
  }
  switch (model.kind) {
    case CameraModelKind::kCahv:
      out += "Model = CAHV = perspective, linear\n";
      break;
    case CameraModelKind::kCahvor:
      out += "Model = CAHVOR = perspective, distortion\n";
      break;
    case CameraModelKind::kCahvore:
      out += "Model = CAHVORE3," + FormatDouble(model.linearity) + " = general\n";
      break;
  }
  out += vec("C", model.c) + vec("A", model.a) + vec("H", model.h) + vec("V", model.v);
  if (model.kind != CameraModelKind::kCahv) out += vec("O", model.o) + vec("R", model.r);
  if (model.kind == CameraModelKind::kCahvore) out += vec("E", model.e);
  out += "Hs = " + FormatDouble(model.Hs()) + "\n";
  out += "Hc = " + FormatDouble(model.Hc()) + "\n";
  out += "Vs = " + FormatDouble(model.Vs()) + "\n";
  out += "Vc = " + FormatDouble(model.Vc()) + "\n";
  out += "Theta = " + FormatDouble(model.Theta()) + "\n";
  return out;
}

Status WriteCameraModel(const CameraModel& model, const std::string& path) {
  if (!WriteFile(path, FormatCameraModel(model))) {
    return Internal(path + ": cannot write the camera model file");
  }
  return Status::Ok();
}

}  // namespace vgm
