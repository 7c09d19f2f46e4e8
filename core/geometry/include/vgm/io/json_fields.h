// Strict reading of JSON configuration objects: every field typed and range-checked, unknown
// fields refused, each error naming the file and the field's path. Header-only (nlohmann_json
// stays out of vgm_core's link interface); users link nlohmann_json themselves.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "vgm/common/status.h"

namespace vgm {

// Reads one JSON object's fields, remembering which it used so that the rest can be refused.
class JsonFields {
 public:
  JsonFields(const nlohmann::json& object, std::string where)
      : object_(object), where_(std::move(where)) {}

  Status Check() const {
    if (object_.is_null()) return Status::Ok();  // absent: every field keeps its default
    if (!object_.is_object()) return InvalidInput(where_ + ": expected an object");
    for (const auto& [key, value] : object_.items()) {
      if (!known_.count(key)) return InvalidInput(Name(key) + ": unknown field");
    }
    return Status::Ok();
  }

  template <typename T>
  Status Number(const std::string& key, T* out, double min, double max) {
    known_.insert(key);
    if (!object_.is_object() || !object_.contains(key)) return Status::Ok();
    const nlohmann::json& v = object_.at(key);
    if (!v.is_number() || (std::is_integral_v<T> && !v.is_number_integer())) {
      return InvalidInput(Name(key) + std::string(": expected ") +
                          (std::is_integral_v<T> ? "an integer" : "a number"));
    }
    const double value = v.get<double>();
    if (!(value >= min && value <= max)) {
      return InvalidInput(Name(key) + ": " + v.dump() + " is outside [" + Fmt(min) + ", " +
                          Fmt(max) + "]");
    }
    *out = v.get<T>();
    return Status::Ok();
  }

  Status String(const std::string& key, std::string* out) {
    known_.insert(key);
    if (!object_.is_object() || !object_.contains(key)) return Status::Ok();
    if (!object_.at(key).is_string()) return InvalidInput(Name(key) + ": expected a string");
    *out = object_.at(key).get<std::string>();
    return Status::Ok();
  }

  Status Strings(const std::string& key, std::vector<std::string>* out) {
    known_.insert(key);
    if (!object_.is_object() || !object_.contains(key)) return Status::Ok();
    const nlohmann::json& v = object_.at(key);
    if (!v.is_array()) return InvalidInput(Name(key) + ": expected an array of strings");
    out->clear();
    for (size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_string()) {
        return InvalidInput(Name(key) + "[" + std::to_string(i) + "]: expected a string");
      }
      out->push_back(v[i].get<std::string>());
    }
    return Status::Ok();
  }

  Status Bool(const std::string& key, bool* out) {
    known_.insert(key);
    if (!object_.is_object() || !object_.contains(key)) return Status::Ok();
    if (!object_.at(key).is_boolean()) return InvalidInput(Name(key) + ": expected true or false");
    *out = object_.at(key).get<bool>();
    return Status::Ok();
  }

  Status Vector3(const std::string& key, Eigen::Vector3d* out) {
    known_.insert(key);
    const nlohmann::json& v = object_.contains(key) ? object_.at(key) : nlohmann::json();
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() ||
        !v[2].is_number()) {
      return InvalidInput(Name(key) + ": expected [x, y, z] in metres");
    }
    *out = Eigen::Vector3d(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
    return Status::Ok();
  }

  // A nested object (or null when absent).
  const nlohmann::json& Child(const std::string& key) {
    known_.insert(key);
    static const nlohmann::json kNull;
    return object_.is_object() && object_.contains(key) ? object_.at(key) : kNull;
  }
  bool Has(const std::string& key) const { return object_.is_object() && object_.contains(key); }
  std::string Name(const std::string& key) const { return where_ + "." + key; }

 private:
  static std::string Fmt(double x) {
    std::ostringstream out;
    out << x;
    return out.str();
  }
  const nlohmann::json& object_;
  std::string where_;
  std::set<std::string> known_;
};

// The JSON document in a file; kInvalidInput naming the file when it cannot be read or parsed.
inline StatusOr<nlohmann::json> ReadJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) return InvalidInput("cannot read the configuration " + path);
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {  // syntax, or a number out of range
    return InvalidInput(path + ": not JSON: " + e.what());
  }
}

// Makes each non-empty relative path relative to the directory of `file` instead.
inline void ResolveRelativeTo(const std::string& file, std::initializer_list<std::string*> paths) {
  const std::filesystem::path base = std::filesystem::path(file).parent_path();
  for (std::string* path : paths) {
    if (!path->empty() && std::filesystem::path(*path).is_relative()) {
      *path = (base / *path).string();
    }
  }
}

}  // namespace vgm
