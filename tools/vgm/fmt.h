// printf-style formatting of one number for the verbs' human-readable reports.
#pragma once

#include <cstdio>
#include <string>

namespace vgm::cli {

inline std::string Fmt(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), format, value);
  return buffer;
}

}  // namespace vgm::cli
