// rover_bench: the daemon's footprint and speed, measured on the real processes (vgm-testbed and
// vgm-roverd on loopback): resident memory, CPU per sol (idle and a capture sweep), time from
// uplink to motion start, and downlink throughput. Prints a Markdown table; asserts nothing.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <numeric>

#include "support/proc_stats.h"
#include "support/rover_harness.h"
#include "vgm/arm/dh_chain.h"
#include "vgm/imaging/fiducial.h"
#include "vgm/rover/sol_clock.h"

namespace {

using vgm::testing::CpuSeconds;
using vgm::testing::RoverHarness;
using vgm::testing::StatusKb;

int64_t NowUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

int Fail(const std::string& what) {
  std::cerr << "rover_bench: " << what << "\n";
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  const int moves = argc > 1 ? std::atoi(argv[1]) : 20;
  const int sweep_poses = argc > 2 ? std::atoi(argv[2]) : 20;
  RoverHarness h(std::filesystem::temp_directory_path() /
                 ("vgm_rover_bench_" + std::to_string(getpid())));
  if (auto e = h.StartTestbed({.joint_speed = 2.0, .watchdog_ms = 1000}); !e.empty())
    return Fail(e);
  nlohmann::json config = h.Config();
  config["motion"] = {{"poll_ms", 20}, {"settle_ms", 100}, {"idle_poll_ms", 1000}};  // the defaults
  if (auto e = h.StartRoverd(config); !e.empty()) return Fail(e);
  const pid_t pid = h.roverd().pid();

  const vgm::DhChain chain(h.nominal().arm);
  const Eigen::Vector3d cameras = 0.5 * (h.nominal().left.c + h.nominal().right.c);
  auto presenting = [&](const Eigen::Vector3d& p) {
    return *vgm::SolvePresenting(chain, p, cameras, chain.MidRange());
  };

  // Idle: what the daemon costs while it waits (status polls of the controller once a second).
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const double idle_cpu0 = CpuSeconds(pid);
  const auto idle_t0 = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(std::chrono::seconds(10));
  const double idle_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - idle_t0).count();
  const double idle_cpu_per_s = (CpuSeconds(pid) - idle_cpu0) / idle_s;

  // Single moves, one per sol: uplink to the testbed's first motion.
  std::vector<double> latency_ms;
  uint64_t sequence = 0;
  for (int i = 0; i < moves; ++i) {
    const Eigen::VectorXd q = presenting({0.87, i % 2 ? -0.16 : -0.04, 0.04});
    const int64_t sol = 1 + i;
    const int64_t t0 = NowUs();
    const auto record =
        h.Uplink(RoverHarness::WithMove(RoverHarness::Body(++sequence, sol), q, false));
    if (record.state() != vgm::v1::PLAN_STATE_PENDING)
      return Fail("move rejected: " + record.reason());
    if (h.WaitFinal(sequence, 30000).state() != vgm::v1::PLAN_STATE_EXECUTED)
      return Fail("move failed");
    latency_ms.push_back(double(h.Truth().last_move_start_unix_us() - t0) / 1000.0);
    if (!h.AdvanceSol().ok()) return Fail("advance sol");
  }
  std::sort(latency_ms.begin(), latency_ms.end());

  // A capture sweep sol: the paper's training trajectory.
  std::vector<Eigen::VectorXd> poses;
  for (int i = 0; i < sweep_poses; ++i) {
    poses.push_back(
        presenting({0.81 + 0.06 * (i % 4), -0.22 + 0.06 * ((i / 4) % 5), 0.01 + 0.06 * (i % 3)}));
  }
  const double sweep_cpu0 = CpuSeconds(pid);
  const auto sweep_t0 = std::chrono::steady_clock::now();
  const int64_t sweep_sol = 1 + moves;
  const auto queued =
      h.Uplink(RoverHarness::WithSweep(RoverHarness::Body(++sequence, sweep_sol), poses));
  if (queued.state() != vgm::v1::PLAN_STATE_PENDING)
    return Fail("sweep rejected: " + queued.reason());
  const auto swept = h.WaitFinal(sequence, 600000);
  if (swept.state() != vgm::v1::PLAN_STATE_EXECUTED) return Fail("sweep failed: " + swept.reason());
  const double sweep_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - sweep_t0).count();
  const double sweep_cpu = CpuSeconds(pid) - sweep_cpu0;

  // Downlink everything, three times (64 KiB chunks).
  std::vector<double> mb_per_s;
  uint64_t bytes = 0;
  size_t images = 0;
  for (int k = 0; k < 3; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto down = h.Downlink(0, 64 * 1024);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!down.error.empty()) return Fail(down.error);
    bytes = down.bytes;
    images = down.images.size();
    mb_per_s.push_back(double(down.bytes) / 1e6 / s);
  }
  std::sort(mb_per_s.begin(), mb_per_s.end());
  const long rss_kb = StatusKb(pid, "VmRSS"), hwm_kb = StatusKb(pid, "VmHWM");

  const double idle_sol_cpu = idle_cpu_per_s * double(vgm::kMarsSolMs) / 1000.0;
  std::printf("| measure | value |\n|---|---|\n");
  std::printf(
      "| daemon resident memory after all of it (VmRSS / peak VmHWM) | %.1f MB / %.1f MB |\n",
      double(rss_kb) / 1024.0, double(hwm_kb) / 1024.0);
  std::printf("| CPU while idle (1 s status polls) | %.2f ms per s, %.1f s per 88 775 s sol |\n",
              idle_cpu_per_s * 1000, idle_sol_cpu);
  std::printf(
      "| CPU for a %d-pose capture sweep sol | %.2f s (%.0f ms per pose; sweep took %.1f s wall) "
      "|\n",
      sweep_poses, sweep_cpu, 1000 * sweep_cpu / sweep_poses, sweep_s);
  std::printf("| uplink to motion start, %d single-move sols | median %.1f ms, max %.1f ms |\n",
              moves, latency_ms[latency_ms.size() / 2], latency_ms.back());
  std::printf(
      "| downlink throughput, %zu images, %.1f MB, 64 KiB chunks (3 runs) | median %.0f MB/s "
      "(%.0f-%.0f) |\n",
      images, double(bytes) / 1e6, mb_per_s[1], mb_per_s.front(), mb_per_s.back());
  return 0;
}
