// A process's footprint from /proc, for the benchmarks.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace vgm::testing {

// CPU time of every thread of a process, seconds, to the nanosecond (schedstat), not the
// 10 ms ticks of /proc/PID/stat.
inline double CpuSeconds(pid_t pid) {
  double total = 0;
  const std::filesystem::path tasks = "/proc/" + std::to_string(pid) + "/task";
  for (const auto& task : std::filesystem::directory_iterator(tasks)) {
    std::ifstream in(task.path() / "schedstat");
    double on_cpu_ns = 0;
    if (in >> on_cpu_ns) total += on_cpu_ns * 1e-9;
  }
  return total;
}

// A /proc/PID/status field in kB (VmRSS, VmHWM).
inline long StatusKb(pid_t pid, const std::string& key) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key + ":", 0) == 0) return std::stol(line.substr(key.size() + 1));
  }
  return -1;
}

}  // namespace vgm::testing
