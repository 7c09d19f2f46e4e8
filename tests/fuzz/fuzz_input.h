// What every fuzz target shares: the input as text, and (for readers that take a path) the
// input written to one temporary file per process.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

namespace vgm::fuzz {

inline std::string Text(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// The same file for every input of this process (the readers under test read it at once).
inline std::string AsFile(const uint8_t* data, size_t size, const char* suffix) {
  static const std::string path = [suffix] {
    std::string p = "/tmp/vgm_fuzz_" + std::to_string(getpid()) + suffix;
    return p;
  }();
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

}  // namespace vgm::fuzz
