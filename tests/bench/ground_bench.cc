// ground_bench: the ground server measured on the real processes (vgm-testbed, vgm-roverd and
// vgm-groundd on loopback): downlink ingest rate including detection, proposal latency through
// gRPC, the server's memory and the database's size per sol. Prints a Markdown table; asserts
// nothing. Arguments: [proposals (200)] [grid points per axis (the testbed grid if 0)].
#include <sqlite3.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <iostream>
#include <thread>

#include "support/ground_harness.h"
#include "support/proc_stats.h"
#include "support/rover_harness.h"
#include "vgm/camera/projection.h"

namespace {

using vgm::testing::GroundHarness;
using vgm::testing::RoverHarness;

int Fail(const std::string& what) {
  std::cerr << "ground_bench: " << what << "\n";
  return 1;
}

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// The database's logical size: its used pages, WAL included (the files' sizes are not: the WAL
// is reused in place).
double DatabaseBytes(const std::filesystem::path& db) {
  sqlite3* handle = nullptr;
  if (sqlite3_open_v2(db.c_str(), &handle, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) return -1;
  auto pragma = [&](const char* sql) {
    sqlite3_stmt* s = nullptr;
    double value = -1;
    if (sqlite3_prepare_v2(handle, sql, -1, &s, nullptr) == SQLITE_OK &&
        sqlite3_step(s) == SQLITE_ROW)
      value = sqlite3_column_double(s, 0);
    sqlite3_finalize(s);
    return value;
  };
  const double bytes =
      (pragma("PRAGMA page_count") - pragma("PRAGMA freelist_count")) * pragma("PRAGMA page_size");
  sqlite3_close(handle);
  return bytes;
}

// Syncs until the plan is final on the ground and its poses observed.
bool AwaitPlan(GroundHarness& ground, uint64_t sequence, int timeout_s) {
  const auto start = std::chrono::steady_clock::now();
  while (Seconds(start) < timeout_s) {
    ground.Sync();
    vgm::v1::Timeline timeline;
    (void)ground.stub().GetTimeline(GroundHarness::As("val").get(), {}, &timeline);
    for (const auto& plan : timeline.plans()) {
      if (plan.sequence() == sequence && plan.state() == "executed" &&
          (plan.kind() != "move" || plan.achieved_px() >= 0)) {
        return true;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  return false;
}

}  // namespace

// `calls` clients each asking for kBurstRounds proposals in a row, all at once, while a viewer
// polls the status: the status calls' latency (ms, sorted) and the proposals' wall time.
constexpr int kBurstRounds = 5;
struct Burst {
  std::vector<double> status_ms;
  double proposals_s = 0;
  int refused = 0;
};
Burst ProposalBurst(GroundHarness& ground, int64_t target_id, int calls) {
  Burst out;
  std::atomic<int> done{0};
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::thread> threads;
  std::atomic<int> refused{0};
  for (int i = 0; i < calls; ++i) {
    threads.emplace_back([&] {
      vgm::v1::ProposeRequest request;
      request.set_target_id(target_id);
      vgm::v1::ProposalList list;
      for (int round = 0; round < kBurstRounds; ++round) {
        if (!ground.stub().Propose(GroundHarness::As("sam", 120000).get(), request, &list).ok())
          ++refused;
      }
      ++done;
    });
  }
  while (done < calls) {
    const auto t = std::chrono::steady_clock::now();
    vgm::v1::GroundStatus status;
    (void)ground.stub().GetStatus(GroundHarness::As("val").get(), {}, &status);
    out.status_ms.push_back(1000 * Seconds(t));
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  for (std::thread& t : threads) t.join();
  out.proposals_s = Seconds(start);
  out.refused = refused;
  std::sort(out.status_ms.begin(), out.status_ms.end());
  return out;
}

int main(int argc, char** argv) {
  const int proposals = argc > 1 ? std::atoi(argv[1]) : 200;
  RoverHarness rover(std::filesystem::temp_directory_path() /
                     ("vgm_ground_bench_" + std::to_string(getpid())));
  if (auto e = rover.StartTestbed({.joint_speed = 4.0}); !e.empty()) return Fail(e);
  if (auto e = rover.StartRoverd(rover.Config()); !e.empty()) return Fail(e);
  auto ground = std::make_unique<GroundHarness>(rover.dir(), rover.keys());
  std::filesystem::copy_file(std::string(VGM_SOURCE_DIR) + "/data/testbed/grid.json",
                             rover.dir() / "grid.json");
  const nlohmann::json config = ground->Config(rover.rover_address());
  if (auto e = ground->Start(config); !e.empty()) return Fail(e);
  const auto db = rover.dir() / "ground.db";
  const double empty_bytes = DatabaseBytes(db);

  // Sol 1: the calibration sweep of the testbed grid.
  vgm::v1::CalibrationRequest calibrate;
  calibrate.set_sol(1);
  calibrate.set_reason("bench");
  vgm::v1::DecideReply reply;
  if (!ground->stub().PlanCalibration(GroundHarness::As("pat").get(), calibrate, &reply).ok())
    return Fail("calibration not approved");
  const int poses = reply.plan().poses();
  if (!AwaitPlan(*ground, reply.plan().sequence(), 900)) return Fail("the sweep did not finish");
  const double sol1_bytes = DatabaseBytes(db);
  const long rss_kb = vgm::testing::StatusKb(ground->process().pid(), "VmRSS");
  const long hwm_kb = vgm::testing::StatusKb(ground->process().pid(), "VmHWM");

  // Ingest from scratch: a second server with an empty database pulls the whole sol when it
  // starts (its images are of another server's plan: detected, not fitted).
  std::filesystem::create_directories(rover.dir() / "fresh");
  GroundHarness fresh(rover.dir() / "fresh", rover.keys());
  std::filesystem::copy_file(rover.dir() / "grid.json", rover.dir() / "fresh" / "grid.json");
  nlohmann::json manual = fresh.Config(rover.rover_address());
  manual["downlink"]["poll_ms"] = 3600000;
  manual["heavy_work_slots"] = 1024;  // the burst below compares it with the bounded server
  const auto ingest_start = std::chrono::steady_clock::now();
  if (auto e = fresh.Start(manual); !e.empty()) return Fail(e);
  const vgm::v1::GroundStatus status = fresh.Sync();  // waits for the start-up pull
  const double ingest_s = Seconds(ingest_start);
  const double ingest_cpu = vgm::testing::CpuSeconds(fresh.process().pid());
  const int images = status.images();

  // Proposal latency through gRPC on the calibrated server.
  const vgm::NominalSystem& nominal = rover.nominal();
  const vgm::v1::DesignateRequest designate =
      GroundHarness::PixelsOf("bench rock", nominal.left, nominal.right, {0.84, -0.13, 0.04});
  vgm::v1::Target target;
  if (!ground->stub().Designate(GroundHarness::As("sam").get(), designate, &target).ok())
    return Fail("designation refused");
  std::vector<double> latency_ms;
  vgm::v1::ProposeRequest propose;
  propose.set_target_id(target.id());
  vgm::v1::ProposalList list;
  for (int i = 0; i < proposals; ++i) {
    const auto start = std::chrono::steady_clock::now();
    if (!ground->stub().Propose(GroundHarness::As("sam").get(), propose, &list).ok())
      return Fail("propose failed");
    latency_ms.push_back(1000 * Seconds(start));
  }
  std::sort(latency_ms.begin(), latency_ms.end());
  auto percentile = [&](double q) {
    return latency_ms[std::min(latency_ms.size() - 1,
                               static_cast<size_t>(q * static_cast<double>(latency_ms.size())))];
  };

  // A burst of static proposals on the calibrated server and the same on the fresh one,
  // configured without the heavy-work bound (as before it), both before any move.
  const vgm::v1::Target fresh_target = [&] {
    vgm::v1::Target t;
    (void)fresh.stub().Designate(GroundHarness::As("sam").get(), designate, &t);
    return t;
  }();
  const Burst bounded = ProposalBurst(*ground, target.id(), proposals);
  const Burst unbounded = ProposalBurst(fresh, fresh_target.id(), proposals);
  auto p99 = [](const std::vector<double>& v) {
    return v.empty() ? 0.0
                     : v[std::min(v.size() - 1,
                                  static_cast<size_t>(0.99 * static_cast<double>(v.size())))];
  };

  // Sol 2: one approved move; the database grows by its plan, images and proposals.
  const double before_move = DatabaseBytes(db);
  if (!rover.AdvanceSol().ok()) return Fail("advance sol");
  if (!ground->Approve("pat", list.proposals(1).id(), 2, &reply).ok()) return Fail("not approved");
  if (!AwaitPlan(*ground, reply.plan().sequence(), 120)) return Fail("the move did not finish");
  const double after_move = DatabaseBytes(db);

  // Online proposals refit with the executed pose re-weighted toward the target.
  std::vector<double> online_ms;
  for (int i = 0; i < 20; ++i) {
    const auto start = std::chrono::steady_clock::now();
    if (!ground->stub().Propose(GroundHarness::As("sam").get(), propose, &list).ok())
      return Fail("online propose failed");
    online_ms.push_back(1000 * Seconds(start));
  }
  std::sort(online_ms.begin(), online_ms.end());

  std::printf("| measure | value |\n|---|---|\n");
  std::printf("| calibration sweep (sol 1) | %d poses, %d images downlinked |\n", poses, images);
  std::printf(
      "| ingest from an empty database, incl. detection | %.1f images/s (%d images in "
      "%.2f s wall from start, %.2f s CPU) |\n",
      images / ingest_s, images, ingest_s, ingest_cpu);
  std::printf(
      "| proposal latency through gRPC (4 algorithms, stored) | p50 %.2f ms, p99 %.2f ms, "
      "max %.2f ms (%d calls) |\n",
      percentile(0.5), percentile(0.99), latency_ms.back(), proposals);
  std::printf(
      "| online proposals (1 observation, HIPS and DHTune refit) | p50 %.1f ms, max %.1f "
      "ms (20 calls) |\n",
      online_ms[online_ms.size() / 2], online_ms.back());
  for (const auto& [label, burst] : {std::pair{"heavy-work slots: default", &bounded},
                                     std::pair{"unbounded (1024 slots)", &unbounded}}) {
    std::printf(
        "| a viewer's status call while %d clients ask for %d proposals each at once, %s | p50 "
        "%.1f ms, p99 %.1f ms, max %.1f ms (%zu calls); the proposals took %.2f s, %d refused |\n",
        proposals, kBurstRounds, label, burst->status_ms[burst->status_ms.size() / 2],
        p99(burst->status_ms), burst->status_ms.back(), burst->status_ms.size(), burst->proposals_s,
        burst->refused);
  }
  std::printf("| vgm-groundd resident memory after sol 1 | %.1f MB (peak %.1f MB) |\n",
              static_cast<double>(rss_kb) / 1024.0, static_cast<double>(hwm_kb) / 1024.0);
  std::printf("| ground.db: empty / after the calibration sol | %.2f MB / %.2f MB |\n",
              empty_bytes / 1e6, sol1_bytes / 1e6);
  std::printf("| ground.db growth for a one-move sol (incl. %d proposal rounds) | %.3f MB |\n",
              proposals, (after_move - before_move) / 1e6);
  fresh.process().Signal(SIGTERM);
  (void)fresh.process().Wait(10000);
  ground->process().Signal(SIGTERM);
  (void)ground->process().Wait(10000);
  return 0;
}
