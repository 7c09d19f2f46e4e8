// The whole stack over many accelerated sols (1 s each): vgm-testbed, vgm-roverd on an automatic
// sol clock, vgm-groundd reaching the rover through a relay whose cable is pulled now and then.
// Each sol a random mix of what a team does: a target designated and proposed, then its best
// proposal approved for a coming sol, or rejected, or approved and withdrawn; now and then the
// controller's link or the ground-rover link dropped. At the end: every plan accounted for
// (each in one final state on the ground, the same as the rover's own outcome, withdrawn ones
// never received), no motion the plans cannot explain, both databases pass integrity_check, and
// the daemons' resident memory levels off. ctest runs 20 sols; VGM_SOAK_SOLS=N for more
// (`bash deploy/soak.sh 500`).
#include <gtest/gtest.h>

#include <random>
#include <thread>

#include "support/ground_harness.h"
#include "support/proc_stats.h"
#include "support/rover_harness.h"
#include "support/sqlite_query.h"
#include "support/tcp_relay.h"

namespace vgm {
namespace {

using testing::GroundHarness;

// The peak in the second half of a series against the first half's (kB).
long LateMinusEarlyPeak(const std::vector<long>& series) {
  long early = 0, late = 0;
  for (size_t i = 0; i < series.size(); ++i) {
    long& peak = i < series.size() / 2 ? early : late;
    peak = std::max(peak, series[i]);
  }
  return late - early;
}

TEST(SolSoak, RandomOperationsOverManySolsLeaveEveryPlanAccountedFor) {
  const char* sols_env = std::getenv("VGM_SOAK_SOLS");
  const int sols = sols_env ? std::atoi(sols_env) : 20;
  ASSERT_GT(sols, 3);
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / ("vgm_sol_soak_" + std::to_string(::getpid()));
  testing::RoverHarness rover(dir);
  // No comms watchdog: a dropped controller link aborts the move and the daemon stops the arm
  // once the link is back; nothing latches a fault only a clear-fault plan would undo.
  ASSERT_EQ(rover.StartTestbed({.joint_speed = 4.0, .watchdog_ms = 0}), "");
  nlohmann::json rover_config = rover.Config();
  rover_config["sol"] = {{"manual", false}, {"length_s", 1}};
  rover_config["modbus"]["retries"] = 1;
  ASSERT_EQ(rover.StartRoverd(rover_config), "");
  const std::string rover_address = rover.rover_address();
  testing::TcpRelay relay(std::stoi(rover_address.substr(rover_address.rfind(':') + 1)));
  GroundHarness ground(rover.dir(), rover.keys());
  ground.WriteGrid({0.81, 0.93}, {-0.16, -0.04}, {0.04});
  nlohmann::json config = ground.Config(relay.address());
  config["downlink"]["poll_ms"] = 150;
  config["rpc_timeout_ms"] = 1000;
  ASSERT_EQ(ground.Start(config), "");

  std::mt19937 rng(500);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::set<uint64_t> approved, withdrawn;
  int designated = 0, rejected = 0, lost_races = 0, controller_drops = 0;
  std::map<std::string, int> refusals;      // what the server said, by code and message head
  std::vector<long> ground_rss, rover_rss;  // kB after each sol
  const auto rover_sol = [&] {
    v1::GroundStatus status;
    (void)ground.stub().GetStatus(GroundHarness::As("val", 2000).get(), {}, &status);
    return status.rover_sol();
  };
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < sols; ++k) {
    const auto sol_start = std::chrono::steady_clock::now();
    const Eigen::Vector3d p(0.82 + 0.1 * unit(rng), -0.15 + 0.1 * unit(rng), 0.04);
    v1::Target target;
    if (ground.stub()
            .Designate(GroundHarness::As("sam", 5000).get(),
                       GroundHarness::PixelsOf("soak " + std::to_string(k), rover.nominal().left,
                                               rover.nominal().right, p),
                       &target)
            .ok()) {
      ++designated;
      grpc::Status proposed;
      const v1::ProposalList proposals = ground.Propose(target.id(), &proposed);
      const v1::Proposal* best = nullptr;
      for (const v1::Proposal& c : proposals.proposals()) {
        if (c.q_rad_size() > 0 &&
            (!best || c.predicted_residual_mm() < best->predicted_residual_mm()))
          best = &c;
      }
      const double action = unit(rng);
      // A withdrawal is for a plan the rover has not received: the link is down meanwhile.
      if (action < 0.15) relay.Pull(1200);
      if (best != nullptr && action < 0.75) {
        v1::DecideReply reply;
        const grpc::Status ok = ground.Approve("pat", best->id(), rover_sol() + 2, &reply);
        if (ok.ok()) {
          approved.insert(reply.plan().sequence());
          if (action < 0.15) {  // approved, then withdrawn at once (it may be uplinked already)
            v1::WithdrawRequest withdraw;
            withdraw.set_sequence(reply.plan().sequence());
            withdraw.set_reason("soak: changed our mind");
            v1::DecideReply after;
            const grpc::Status w =
                ground.stub().Withdraw(GroundHarness::As("quinn", 5000).get(), withdraw, &after);
            if (w.ok()) {
              withdrawn.insert(reply.plan().sequence());
            } else {
              ++refusals["withdraw " + std::to_string(w.error_code()) + " " +
                         w.error_message().substr(0, 60)];
              EXPECT_TRUE(w.error_code() == grpc::StatusCode::FAILED_PRECONDITION ||
                          w.error_code() == grpc::StatusCode::ABORTED)
                  << w.error_code() << " " << w.error_message();
              ++lost_races;
            }
          }
        } else {
          ++lost_races;  // the sol is taken or the window moved on: said, not hidden
          ++refusals["approve " + std::to_string(ok.error_code()) + " " +
                     ok.error_message().substr(0, 60)];
          EXPECT_TRUE(ok.error_code() == grpc::StatusCode::ABORTED ||
                      ok.error_code() == grpc::StatusCode::FAILED_PRECONDITION ||
                      ok.error_code() == grpc::StatusCode::INVALID_ARGUMENT ||
                      ok.error_code() == grpc::StatusCode::UNAVAILABLE)
              << ok.error_code() << " " << ok.error_message();
        }
      } else if (best != nullptr && action < 0.9) {
        v1::DecideRequest reject;
        reject.set_proposal_id(best->id());
        reject.set_reason("soak: not this one");
        v1::DecideReply reply;
        if (ground.stub().Decide(GroundHarness::As("pat", 5000).get(), reject, &reply).ok())
          ++rejected;
      }
    }
    const double fault = unit(rng);
    if (fault < 0.06) {
      relay.Pull(1500);
    } else if (fault < 0.12) {
      grpc::ClientContext context;
      v1::DropLinkRequest drop;
      drop.set_duration_ms(400);
      v1::DropLinkReply dropped;
      if (rover.testbed_stub().DropLink(&context, drop, &dropped).ok()) ++controller_drops;
    }
    ground_rss.push_back(testing::StatusKb(ground.process().pid(), "VmRSS"));
    rover_rss.push_back(testing::StatusKb(rover.roverd().pid(), "VmRSS"));
    std::this_thread::sleep_until(sol_start + std::chrono::seconds(1));
  }

  // Wind down: the last approvals' sols pass, everything is downlinked and final.
  std::map<uint64_t, v1::Plan> plans;
  const auto read_plans = [&] {
    plans.clear();
    v1::TimelineRequest page;
    page.set_limit(1000);
    while (true) {
      v1::Timeline timeline;
      if (!ground.stub().GetTimeline(GroundHarness::As("val").get(), page, &timeline).ok()) return;
      for (const v1::Plan& p : timeline.plans()) plans[p.sequence()] = p;
      if (timeline.next_after_sequence() == 0) return;
      page.set_after_sequence(timeline.next_after_sequence());
    }
  };
  const auto all_final = [&] {
    for (const auto& [sequence, p] : plans) {
      if (p.state() != "executed" && p.state() != "aborted" && p.state() != "rejected")
        return false;
      if (p.state() == "executed" && p.poses_downlinked() < p.poses_done()) return false;
    }
    return true;
  };
  const auto wind_down = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  do {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    (void)ground.Sync();
    read_plans();
  } while (!all_final() && std::chrono::steady_clock::now() < wind_down);
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  // Every plan accounted for: on the ground each is final, and is what the rover says it is.
  ASSERT_TRUE(all_final());
  EXPECT_EQ(plans.size(), approved.size());
  const testing::Downlinked down = rover.Downlink();
  ASSERT_EQ(down.error, "");
  std::map<std::string, int> states;
  int executed_moves = 0, aborted = 0;
  for (const uint64_t sequence : approved) {
    ASSERT_TRUE(plans.count(sequence)) << "approved plan " << sequence << " lost";
    const v1::Plan& p = plans.at(sequence);
    ++states[p.state()];
    const auto outcome = down.outcomes.find(sequence);
    if (withdrawn.count(sequence)) {
      EXPECT_EQ(p.state(), "rejected");
      EXPECT_NE(p.rover_reason().find("withdrawn by quinn"), std::string::npos) << p.rover_reason();
      EXPECT_EQ(outcome, down.outcomes.end()) << "the rover received withdrawn plan " << sequence;
      continue;
    }
    // A plan the rover received has exactly one final outcome there, the ground's state.
    if (outcome != down.outcomes.end()) {
      int finals = 0;
      for (const v1::PlanRecord& r : outcome->second) {
        finals += r.state() == v1::PLAN_STATE_EXECUTED || r.state() == v1::PLAN_STATE_ABORTED ||
                  r.state() == v1::PLAN_STATE_REJECTED;
      }
      EXPECT_EQ(finals, 1) << "plan " << sequence;
    } else {
      // Never uplinked (the link was down until its sol passed): refused on the ground.
      EXPECT_EQ(p.state(), "rejected") << "plan " << sequence << " neither received nor refused";
    }
    executed_moves += p.state() == "executed";
    aborted += p.state() == "aborted";
  }
  // No motion the plans cannot explain: one per executed move, at most one per aborted one.
  const v1::TestbedTruth truth = rover.Truth();
  EXPECT_GE(static_cast<int>(truth.moves_started()), executed_moves);
  EXPECT_LE(static_cast<int>(truth.moves_started()), executed_moves + aborted);

  ground.process().Signal(SIGTERM);
  ASSERT_EQ(ground.process().Wait(10000), 0);
  rover.roverd().Signal(SIGTERM);
  ASSERT_EQ(rover.roverd().Wait(10000), 0);
  EXPECT_EQ(testing::QueryText(rover.dir() / "ground.db", "PRAGMA integrity_check"), "ok");
  EXPECT_EQ(testing::QueryText(rover.dir() / "rover.db", "PRAGMA integrity_check"), "ok");

  std::string summary;
  for (const auto& [state, n] : states) summary += " " + state + " " + std::to_string(n);
  for (const auto& [what, n] : refusals) std::printf("  refused %d x: %s\n", n, what.c_str());
  std::printf(
      "%d sols in %.0f s: %d designated, %zu approved (%zu withdrawn), %d rejected, %d "
      "refused approvals or withdrawals, %d relay pulls, %d controller link drops; plans:%s; "
      "%d motions; RSS ground %ld -> %ld kB, rover %ld -> %ld kB\n",
      sols, elapsed_s, designated, approved.size(), withdrawn.size(), rejected, lost_races,
      relay.pulls(), controller_drops, summary.c_str(), static_cast<int>(truth.moves_started()),
      ground_rss.front(), ground_rss.back(), rover_rss.front(), rover_rss.back());
  std::printf("  RSS (kB) at each tenth of the sols: ground");
  for (int t = 1; t <= 10; ++t) std::printf(" %ld", ground_rss[ground_rss.size() * t / 10 - 1]);
  std::printf("; rover");
  for (int t = 1; t <= 10; ++t) std::printf(" %ld", rover_rss[rover_rss.size() * t / 10 - 1]);
  std::printf("\n");
  EXPECT_GT(executed_moves, 0);
  const long ground_growth_kb = LateMinusEarlyPeak(ground_rss);
  const long rover_growth_kb = LateMinusEarlyPeak(rover_rss);
  std::printf("  second half's peak over the first half's: ground %ld kB, rover %ld kB\n",
              ground_growth_kb, rover_growth_kb);
#if !defined(__SANITIZE_ADDRESS__)  // ASan's quarantine keeps freed memory resident
  EXPECT_LT(ground_growth_kb, 16 * 1024);
  EXPECT_LT(rover_growth_kb, 16 * 1024);
#endif
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace vgm
