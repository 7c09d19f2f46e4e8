// vgmctl: the science team's and rover planners' command line to vgm-groundd (docs/ground.md).
// Tables for people, --json for tools. Exit codes: 0 ok, 2 bad input, 3 no solution (out of
// view or reach, no unambiguous stereo match), 4 conflict (stale proposal, sol taken, already
// decided), 5 unknown token or role not allowed, 1 anything else (server unreachable).
#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <thread>

#include "vgm/client/tls_flags.h"
#include "vgm/common/clock.h"
#include "vgm/common/command_line.h"
#include "vgm/rpc/grpc_status.h"
#include "vgm/v1/ground.grpc.pb.h"
#include "vgm/v1/rover.grpc.pb.h"
#include "vgm/v1/testbed.grpc.pb.h"

namespace {

struct Options {
  std::string server = "127.0.0.1:50060";  // deploy/ground.json's listen address
  std::string token;
  bool json = false;
  int timeout_ms = 60000;
};

long long L(int64_t x) { return static_cast<long long>(x); }
unsigned long long U(uint64_t x) { return static_cast<unsigned long long>(x); }

std::string Fmt(const char* format, double x) {
  char text[64];
  std::snprintf(text, sizeof(text), format, x);
  return text;
}

bool ParsePixel(const std::string& text, vgm::v1::Pixel* out) {
  std::istringstream in(text);
  double u = 0, v = 0;
  char comma = 0;
  if (!(in >> u >> comma >> v) || comma != ',' || !in.eof()) return false;
  out->set_u(u);
  out->set_v(v);
  return true;
}

void PrintJson(const google::protobuf::Message& message) {
  std::string text;
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.preserve_proto_field_names = true;
  (void)google::protobuf::util::MessageToJsonString(message, &text, options);
  std::cout << text;
}

std::string Joints(const google::protobuf::RepeatedField<double>& q) {
  std::string out;
  for (int i = 0; i < q.size(); ++i) out += (i ? " " : "") + Fmt("%.4f", q[i]);
  return out;
}

std::string Mm(double x) { return x < 0 ? "-" : Fmt("%.2f", x); }

void PrintProposals(const vgm::v1::ProposalList& list) {
  std::printf("%-6s %-7s %-12s %-6s %-7s %-10s %-9s %s\n", "id", "target", "algorithm", "model",
              "online", "predicted", "status", "joint command (rad) / note");
  for (const auto& p : list.proposals()) {
    std::printf("%-6lld %-7lld %-12s %-6lld %-7d %-10s %-9s %s\n", L(p.id()), L(p.target_id()),
                p.algorithm().c_str(), L(p.model_id()), p.online_samples(),
                p.q_rad_size() ? (Fmt("%.3f", p.predicted_residual_mm()) + " mm").c_str() : "-",
                p.status().c_str(), p.q_rad_size() ? Joints(p.q_rad()).c_str() : p.note().c_str());
  }
}

void PrintPlans(const google::protobuf::RepeatedPtrField<vgm::v1::Plan>& plans) {
  std::printf("%-4s %-5s %-28s %-12s %-11s %-10s %-10s %-10s %s\n", "sol", "seq", "plan",
              "algorithm", "state", "predicted", "achieved", "achieved", "approved by / reason");
  std::printf("%-4s %-5s %-28s %-12s %-11s %-10s %-10s %-10s\n", "", "", "", "", "", "(mm)", "(px)",
              "(mm)");
  for (const auto& p : plans) {
    std::printf("%-4lld %-5llu %-28s %-12s %-11s %-10s %-10s %-10s %s: %s%s\n", L(p.sol()),
                U(p.sequence()), p.plan_id().c_str(), p.algorithm().c_str(), p.state().c_str(),
                Mm(p.predicted_residual_mm()).c_str(),
                p.achieved_px() < 0 ? "-" : Fmt("%.3f", p.achieved_px()).c_str(),
                Mm(p.achieved_mm()).c_str(), p.approved_by().c_str(), p.reason().c_str(),
                p.rover_reason().empty() ? "" : (" [rover: " + p.rover_reason() + "]").c_str());
  }
}

void PrintTarget(const vgm::v1::Target& t) {
  std::printf(
      "target %lld '%s' by %s: left (%.2f, %.2f) right (%.2f, %.2f)%s, p_Rover (%.4f, "
      "%.4f, %.4f) m\n",
      L(t.id()), t.name().c_str(), t.designated_by().c_str(), t.left().u(), t.left().v(),
      t.right().u(), t.right().v(),
      t.correlation_score() != 0
          ? (" matched with score " + Fmt("%.3f", t.correlation_score())).c_str()
          : "",
      t.p_rover_size() == 3 ? t.p_rover(0) : 0.0, t.p_rover_size() == 3 ? t.p_rover(1) : 0.0,
      t.p_rover_size() == 3 ? t.p_rover(2) : 0.0);
}

void PrintStatus(const vgm::v1::GroundStatus& s) {
  std::printf(
      "rover: %s, sol %lld; downlink cursor %llu; images %d (%d refused); calibration "
      "samples %d; detections refused %d\n",
      s.rover_reachable() ? "reachable" : "unreachable", L(s.rover_sol()), U(s.downlink_cursor()),
      s.images(), s.images_refused(), s.samples(), s.detections_refused());
  for (const auto& m : s.models()) {
    std::printf("  model %-4lld %-12s %3d samples, residual %.3f -> %.3f %s\n", L(m.id()),
                m.algorithm().c_str(), m.sample_count(), m.residual_before(), m.residual_after(),
                m.residual_unit().c_str());
  }
  if (!s.last_error().empty()) std::printf("last error: %s\n", s.last_error().c_str());
}

int Report(const grpc::Status& status) {
  if (status.ok()) return 0;
  std::cerr << "vgmctl: " << status.error_message() << "\n";
  return vgm::ExitCode(status);
}

// One line of a plan's progress: a bar of poses executed, then the counts.
std::string ProgressLine(const vgm::v1::Plan& p) {
  const int total = std::max(p.poses(), 1);
  constexpr int kWidth = 30;
  std::string bar(kWidth, ' ');
  const auto fill = [&](int n, char c) {
    for (int i = 0; i < std::min(kWidth, n * kWidth / total); ++i) bar[static_cast<size_t>(i)] = c;
  };
  fill(p.poses_done(), '-');        // executed on the rover
  fill(p.poses_downlinked(), '=');  // and on the ground
  fill(p.poses_detected(), '#');    // and the fiducial found in both images
  char line[256];
  std::snprintf(line, sizeof(line),
                "%s [%s] %-9s executed %d/%d  downlinked %d  detected %d (%d found)",
                p.plan_id().c_str(), bar.c_str(), p.state().c_str(), p.poses_done(), p.poses(),
                p.poses_downlinked(), p.poses_observed(), p.poses_detected());
  return line;
}

// A list command's paging: --after KEY, --limit N (1..max_limit), --newest.
struct PageFlags {
  int64_t after = 0;
  int limit = 0;
  bool newest = false;
};

void AddPageOptions(CLI::App* command, PageFlags* page, const std::string& what,
                    const std::string& key, int max_limit = 1000, int default_limit = 500) {
  command->add_option("--after", page->after, what + " after this " + key)
      ->check(CLI::NonNegativeNumber);
  command
      ->add_option("--limit", page->limit,
                   what + " per page (default " + std::to_string(default_limit) + ")")
      ->check(CLI::Range(1, max_limit));
  command->add_flag("--newest", page->newest, "the newest " + what + " instead");
}

template <typename Request>
Request PageRequestOf(const PageFlags& page) {
  Request request;
  request.set_limit(page.limit);
  request.set_newest(page.newest);
  return request;
}

void PrintMore(const std::string& command, int64_t next) {
  if (next != 0) std::printf("(more: vgmctl %s --after %lld)\n", command.c_str(), L(next));
}

// Polls the timeline until the plan is final and every executed pose is through the detector.
int Watch(vgm::v1::GroundService::Stub& stub, const Options& o, uint64_t sequence, int timeout_s) {
  const bool tty = isatty(STDOUT_FILENO) != 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(timeout_s);
  std::string last;
  while (std::chrono::steady_clock::now() < deadline) {
    grpc::ClientContext context;
    context.set_deadline(vgm::DeadlineAfterMs(o.timeout_ms));
    if (!o.token.empty()) context.AddMetadata("authorization", "Bearer " + o.token);
    vgm::v1::TimelineRequest request;  // the page of one plan: the one after sequence - 1
    request.set_after_sequence(sequence - 1);
    request.set_limit(1);
    vgm::v1::Timeline timeline;
    const grpc::Status result = stub.GetTimeline(&context, request, &timeline);
    if (!result.ok()) return Report(result);
    const vgm::v1::Plan* plan = nullptr;
    for (const auto& p : timeline.plans()) {
      if (p.sequence() == sequence) plan = &p;
    }
    if (plan == nullptr) {
      std::cerr << "vgmctl: no plan with sequence " << U(sequence) << "\n";
      return 2;
    }
    const std::string line = ProgressLine(*plan);
    if (line != last) {
      std::printf(tty ? "\r%s" : "%s\n", line.c_str());
      std::fflush(stdout);
      last = line;
    }
    const std::string& state = plan->state();
    if (state == "rejected" || state == "aborted") {
      std::printf("%s%s: %s\n", tty ? "\n" : "", state.c_str(), plan->rover_reason().c_str());
      return 3;
    }
    if (state == "executed" && plan->poses_observed() >= plan->poses_done() &&
        plan->poses_downlinked() >= plan->poses_done()) {
      if (tty) std::printf("\n");
      return 0;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  std::fprintf(stderr, "%svgmctl: plan %llu not finished after %d s\n", tty ? "\n" : "",
               U(sequence), timeout_s);
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (const char* server = std::getenv("VGM_SERVER")) o.server = server;
  if (const char* token = std::getenv("VGM_TOKEN")) o.token = token;
  CLI::App app{"vgmctl: designate targets, review and decide proposals, follow the sols"};
  app.add_option("--server", o.server, "vgm-groundd's address (env VGM_SERVER)");
  app.add_option("--token", o.token, "your bearer token (env VGM_TOKEN)");
  vgm::TlsOptions tls;
  vgm::client::AddTlsFlags(app, &tls);
  app.add_flag("--json", o.json, "print the reply as JSON");
  app.add_option("--timeout-ms", o.timeout_ms, "per call")->check(CLI::Range(100, 3600000));
  app.require_subcommand(1);

  auto* status = app.add_subcommand("status", "the server's view: rover, downlink, models");
  auto* sync = app.add_subcommand("sync", "pull the downlink now, then show the status");

  std::string name, left, right, image;
  auto* designate = app.add_subcommand(
      "designate",
      "designate a target: a pixel pair, or a left pixel matched along the epipolar "
      "curve of a downlinked pair (science)");
  designate->add_option("name", name, "the target's name")->required();
  designate->add_option("--left", left, "left-image pixel u,v")->required();
  designate->add_option("--right", right, "right-image pixel u,v (else: stereo correlation)");
  designate->add_option("--image", image, "the stereo pair PLAN:POSE (default: the newest)");

  auto* targets = app.add_subcommand("targets", "list the targets");
  PageFlags target_page, plan_page, audit_page;
  AddPageOptions(targets, &target_page, "targets", "id");
  int64_t target_id = 0, proposal_id = 0, sol = 0;
  std::string reason;
  auto* propose = app.add_subcommand("propose", "compute a proposal per algorithm for a target");
  propose->add_option("target", target_id)->required();
  auto* proposals = app.add_subcommand("proposals", "list proposals (of one target)");
  proposals->add_option("target", target_id);
  PageFlags proposal_page;
  AddPageOptions(proposals, &proposal_page, "proposals", "id");
  auto* approve = app.add_subcommand("approve", "approve a proposal for a sol (planner)");
  approve->add_option("proposal", proposal_id)->required();
  approve->add_option("--sol", sol, "the sol to execute in")->required();
  approve->add_option("--reason", reason, "why")->required();
  auto* reject = app.add_subcommand("reject", "reject a proposal (planner)");
  reject->add_option("proposal", proposal_id)->required();
  reject->add_option("--reason", reason, "why")->required();
  uint64_t withdraw_sequence = 0;
  auto* withdraw = app.add_subcommand(
      "withdraw", "withdraw an approved plan the rover has not received yet (planner)");
  withdraw->add_option("sequence", withdraw_sequence, "the plan's sequence")->required();
  withdraw->add_option("--reason", reason, "why")->required();
  auto* calibrate = app.add_subcommand("calibrate", "approve the calibration sweep for a sol");
  calibrate->add_option("--sol", sol)->required();
  calibrate->add_option("--reason", reason)->required();
  auto* timeline = app.add_subcommand("timeline", "the sols: plans, states, predicted, achieved");
  AddPageOptions(timeline, &plan_page, "plans", "sequence");
  uint64_t watch_sequence = 0;
  int watch_timeout_s = 3600;
  auto* watch = app.add_subcommand(
      "watch",
      "follow a plan until it is executed and observed: poses executed, downlinked and "
      "detected (exit 0; 3 when the rover aborted or refused it)");
  watch->add_option("sequence", watch_sequence, "the plan's sequence number")
      ->required()
      ->check(CLI::PositiveNumber);
  watch->add_option("--timeout-s", watch_timeout_s, "give up after this long (exit 1)")
      ->check(CLI::Range(1, 86400));
  auto* history = app.add_subcommand("history", "a target's proposals, decisions and plans");
  history->add_option("target", target_id)->required();
  PageFlags history_page;
  AddPageOptions(history, &history_page, "proposals (with their decisions and plans)",
                 "proposal id", 200, 100);
  auto* audit = app.add_subcommand("audit", "the audit log");
  AddPageOptions(audit, &audit_page, "entries", "id");
  std::string rover;
  int64_t sols = 1;
  auto* advance = app.add_subcommand("sim-advance-sol",
                                     "simulation only: advance a manual-clock rover daemon's sol");
  advance->add_option("--rover", rover, "vgm-roverd's address")->required();
  advance->add_option("sols", sols)->check(CLI::Range(1, 1000));
  std::string testbed;
  auto* truth = app.add_subcommand(
      "sim-truth", "simulation only: the testbed's true tool point (x,y,z in the rover frame, m)");
  truth->add_option("--testbed", testbed, "vgm-testbed's gRPC address")->required();
  if (auto exit = vgm::ParseCommandLine<CLI::ParseError>(app, argc, argv)) return *exit;

  // One TLS identity for every daemon this reaches (sim-advance-sol, sim-truth included).
  auto credentials = [&tls](const std::string& target) {
    auto made = vgm::MakeChannelCredentials(tls, target, "--tls-ca");
    if (!made.ok()) {
      std::fprintf(stderr, "vgmctl: %s\n", made.status().message().c_str());
      std::exit(2);
    }
    return *made;
  };
  auto channel = grpc::CreateChannel(o.server, credentials(o.server));
  auto stub = vgm::v1::GroundService::NewStub(channel);
  grpc::ClientContext context;
  context.set_deadline(vgm::DeadlineAfterMs(o.timeout_ms));
  if (!o.token.empty()) context.AddMetadata("authorization", "Bearer " + o.token);

  if (advance->parsed()) {
    auto rover_stub =
        vgm::v1::RoverService::NewStub(grpc::CreateChannel(rover, credentials(rover)));
    vgm::v1::AdvanceSolRequest request;
    request.set_sols(sols);
    vgm::v1::RoverStatus reply;
    grpc::ClientContext rover_context;
    rover_context.set_deadline(vgm::DeadlineAfterMs(10000));
    const grpc::Status result = rover_stub->AdvanceSol(&rover_context, request, &reply);
    if (result.ok()) std::printf("rover sol %lld\n", L(reply.sol()));
    return Report(result);
  }
  if (truth->parsed()) {
    auto testbed_stub =
        vgm::v1::TestbedService::NewStub(grpc::CreateChannel(testbed, credentials(testbed)));
    vgm::v1::TestbedTruth reply;
    grpc::ClientContext testbed_context;
    testbed_context.set_deadline(vgm::DeadlineAfterMs(10000));
    const grpc::Status result =
        testbed_stub->GetTruth(&testbed_context, vgm::v1::TruthRequest(), &reply);
    if (!result.ok()) return Report(result);
    if (o.json) {
      PrintJson(reply);
    } else {
      std::printf("x,y,z\n%.9g,%.9g,%.9g\n", reply.tool_x(), reply.tool_y(), reply.tool_z());
    }
    return 0;
  }
  if (status->parsed() || sync->parsed()) {
    vgm::v1::GroundStatus reply;
    const grpc::Status result = sync->parsed()
                                    ? stub->Sync(&context, vgm::v1::SyncRequest(), &reply)
                                    : stub->GetStatus(&context, vgm::v1::SyncRequest(), &reply);
    if (!result.ok()) return Report(result);
    o.json ? PrintJson(reply) : PrintStatus(reply);
    return 0;
  }
  if (designate->parsed()) {
    vgm::v1::DesignateRequest request;
    request.set_name(name);
    if (!ParsePixel(left, request.mutable_left())) {
      std::cerr << "vgmctl: --left: expected u,v, got '" << left << "'\n";
      return 2;
    }
    if (!right.empty()) {
      if (!ParsePixel(right, request.mutable_right())) {
        std::cerr << "vgmctl: --right: expected u,v, got '" << right << "'\n";
        return 2;
      }
    }
    if (!image.empty()) {
      unsigned long long plan = 0;
      int pose = 0;
      char tail = 0;
      if (std::sscanf(image.c_str(), "%llu:%d%c", &plan, &pose, &tail) != 2 || plan == 0) {
        std::cerr << "vgmctl: --image: expected PLAN:POSE, got '" << image << "'\n";
        return 2;
      }
      request.set_image_plan(plan);
      request.set_image_pose(pose);
    }
    vgm::v1::Target reply;
    const grpc::Status result = stub->Designate(&context, request, &reply);
    if (!result.ok()) return Report(result);
    o.json ? PrintJson(reply) : PrintTarget(reply);
    return 0;
  }
  if (targets->parsed()) {
    auto request = PageRequestOf<vgm::v1::ListTargetsRequest>(target_page);
    request.set_after_id(target_page.after);
    vgm::v1::TargetList reply;
    const grpc::Status result = stub->ListTargets(&context, request, &reply);
    if (!result.ok()) return Report(result);
    if (o.json) {
      PrintJson(reply);
    } else {
      for (const auto& t : reply.targets()) PrintTarget(t);
      PrintMore("targets", reply.next_after_id());
    }
    return 0;
  }
  if (propose->parsed() || proposals->parsed()) {
    vgm::v1::ProposalList reply;
    grpc::Status result;
    if (propose->parsed()) {
      vgm::v1::ProposeRequest request;
      request.set_target_id(target_id);
      result = stub->Propose(&context, request, &reply);
    } else {
      auto request = PageRequestOf<vgm::v1::ListProposalsRequest>(proposal_page);
      request.set_target_id(target_id);
      request.set_after_id(proposal_page.after);
      result = stub->ListProposals(&context, request, &reply);
    }
    if (!result.ok()) return Report(result);
    o.json ? PrintJson(reply) : PrintProposals(reply);
    if (!o.json) PrintMore("proposals", reply.next_after_id());
    return 0;
  }
  if (approve->parsed() || reject->parsed() || calibrate->parsed() || withdraw->parsed()) {
    vgm::v1::DecideReply reply;
    grpc::Status result;
    if (withdraw->parsed()) {
      vgm::v1::WithdrawRequest request;
      request.set_sequence(withdraw_sequence);
      request.set_reason(reason);
      result = stub->Withdraw(&context, request, &reply);
    } else if (calibrate->parsed()) {
      vgm::v1::CalibrationRequest request;
      request.set_sol(sol);
      request.set_reason(reason);
      result = stub->PlanCalibration(&context, request, &reply);
    } else {
      vgm::v1::DecideRequest request;
      request.set_proposal_id(proposal_id);
      request.set_approve(approve->parsed());
      request.set_reason(reason);
      request.set_sol(sol);
      result = stub->Decide(&context, request, &reply);
    }
    if (!result.ok()) return Report(result);
    if (o.json) {
      PrintJson(reply);
    } else if (reply.has_plan()) {
      std::printf("plan %s (sequence %llu, %d poses) for sol %lld: %s%s\n",
                  reply.plan().plan_id().c_str(), U(reply.plan().sequence()), reply.plan().poses(),
                  L(reply.plan().sol()), reply.plan().state().c_str(),
                  withdraw->parsed() ? " (withdrawn)" : "");
    } else {
      std::printf("proposal %lld rejected\n", L(proposal_id));
    }
    return 0;
  }
  if (timeline->parsed()) {
    auto request = PageRequestOf<vgm::v1::TimelineRequest>(plan_page);
    request.set_after_sequence(static_cast<uint64_t>(plan_page.after));
    vgm::v1::Timeline reply;
    const grpc::Status result = stub->GetTimeline(&context, request, &reply);
    if (!result.ok()) return Report(result);
    if (o.json) {
      PrintJson(reply);
    } else {
      std::printf("rover sol %lld, %lld plans\n", L(reply.rover_sol()), L(reply.total()));
      PrintPlans(reply.plans());
      PrintMore("timeline", static_cast<int64_t>(reply.next_after_sequence()));
    }
    return 0;
  }
  if (watch->parsed()) return Watch(*stub, o, watch_sequence, watch_timeout_s);
  if (history->parsed()) {
    auto request = PageRequestOf<vgm::v1::TargetRequest>(history_page);
    request.set_target_id(target_id);
    request.set_after_id(history_page.after);
    vgm::v1::TargetHistory reply;
    const grpc::Status result = stub->GetTargetHistory(&context, request, &reply);
    if (!result.ok()) return Report(result);
    if (o.json) {
      PrintJson(reply);
      return 0;
    }
    PrintTarget(reply.target());
    vgm::v1::ProposalList list;
    *list.mutable_proposals() = reply.proposals();
    PrintProposals(list);
    for (const auto& d : reply.decisions()) {
      std::printf("proposal %lld %s by %s: %s\n", L(d.proposal_id()),
                  d.approve() ? "approved" : "rejected", d.user().c_str(), d.reason().c_str());
    }
    PrintPlans(reply.plans());
    std::printf("%lld proposals in all\n", L(reply.total()));
    PrintMore("history " + std::to_string(target_id), reply.next_after_id());
    return 0;
  }
  if (audit->parsed()) {
    auto request = PageRequestOf<vgm::v1::AuditRequest>(audit_page);
    request.set_after_id(audit_page.after);
    vgm::v1::AuditLog reply;
    const grpc::Status result = stub->GetAudit(&context, request, &reply);
    if (!result.ok()) return Report(result);
    if (o.json) {
      PrintJson(reply);
    } else {
      for (const auto& e : reply.entries()) {
        std::printf("%-5lld %lld %-10s %-14s %s\n", L(e.id()), L(e.unix_ms()), e.user().c_str(),
                    e.action().c_str(), e.detail().c_str());
      }
      PrintMore("audit", reply.next_after_id());
    }
    return 0;
  }
  return 2;
}
