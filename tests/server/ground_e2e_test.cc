// The whole sol cycle on loopback: vgm-testbed, vgm-roverd and vgm-groundd as real processes,
// driven through GroundService as the science team and the rover planners would.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <thread>
#include <vector>

#include "support/ground_harness.h"
#include "support/rover_harness.h"
#include "vgm/camera/projection.h"
#include "vgm/sim/simulated_truth.h"

namespace vgm {
namespace {

using testing::GroundHarness;
using testing::RoverHarness;

constexpr uint64_t kSeed = 5;  // the testbed's truth

class GroundEndToEnd : public ::testing::Test {
 protected:
  void StartAll() {
    rover_ = std::make_unique<RoverHarness>(std::filesystem::path(::testing::TempDir()) /
                                            ("vgm_ground_e2e_" + std::to_string(::getpid())));
    ASSERT_EQ(rover_->StartTestbed({.joint_speed = 4.0, .seed = kSeed}), "");
    ASSERT_EQ(rover_->StartRoverd(rover_->Config()), "");
    ground_ = std::make_unique<GroundHarness>(rover_->dir(), rover_->keys());
    ground_->WriteGrid({0.75, 0.87, 0.99}, {-0.22, -0.10, 0.02}, {-0.05, 0.07, 0.13});
    ASSERT_EQ(ground_->Start(ground_->Config(rover_->rover_address())), "");
  }
  void TearDown() override {
    if (ground_) {
      ground_->process().Signal(SIGTERM);
      EXPECT_EQ(ground_->process().Wait(10000), 0) << ground_->process().Log();
    }
  }

  // Syncs until the plan's state is final on the ground and its poses are observed.
  v1::Plan WaitObserved(uint64_t sequence, int timeout_ms) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    v1::Plan last;
    while (std::chrono::steady_clock::now() < deadline) {
      ground_->Sync();
      v1::Timeline timeline;
      EXPECT_TRUE(ground_->stub().GetTimeline(GroundHarness::As("val").get(), {}, &timeline).ok());
      for (const v1::Plan& plan : timeline.plans()) {
        if (plan.sequence() != sequence) continue;
        last = plan;
        const bool final =
            plan.state() == "executed" || plan.state() == "rejected" || plan.state() == "aborted";
        if (final &&
            (plan.kind() != "move" || plan.achieved_px() >= 0 || plan.state() != "executed")) {
          return plan;
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    return last;
  }

  v1::ProposalList Propose(int64_t target_id) {
    grpc::Status status;
    v1::ProposalList reply = ground_->Propose(target_id, &status);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return reply;
  }
  static const v1::Proposal* Find(const v1::ProposalList& list, const std::string& algorithm) {
    for (const v1::Proposal& p : list.proposals()) {
      if (p.algorithm() == algorithm) return &p;
    }
    return nullptr;
  }
  Eigen::Vector3d TrueTool() {
    const v1::TestbedTruth truth = rover_->Truth();
    return {truth.tool_x(), truth.tool_y(), truth.tool_z()};
  }

  std::unique_ptr<RoverHarness> rover_;
  std::unique_ptr<GroundHarness> ground_;
};

TEST_F(GroundEndToEnd, CalibrateDesignateApproveHipsThenOnlineImproves) {
  ASSERT_NO_FATAL_FAILURE(StartAll());
  const NominalSystem& nominal = rover_->nominal();
  const SimulatedTruth truth = SimulatedTruth::Draw(nominal, *ErrorSources::Parse("all"), kSeed);

  // Sol 1: the calibration sweep.
  v1::CalibrationRequest calibrate;
  calibrate.set_sol(1);
  calibrate.set_reason("first calibration");
  v1::DecideReply approved;
  grpc::Status status =
      ground_->stub().PlanCalibration(GroundHarness::As("pat").get(), calibrate, &approved);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(approved.plan().poses(), 27);
  // As the rover acknowledged it (the downlink may already say it started).
  EXPECT_TRUE(approved.plan().state() == "pending" || approved.plan().state() == "executing")
      << approved.plan().state();
  // vgmctl follows the sweep to its end (the ground pulls the downlink by itself): a line per
  // change of poses executed, downlinked and detected, the last one complete.
  {
    const std::string command = std::string(VGMCTL_BINARY) + " --server " + ground_->address() +
                                " --token token-val-viewer watch " +
                                std::to_string(approved.plan().sequence()) + " --timeout-s 240";
    FILE* pipe = popen(command.c_str(), "r");
    ASSERT_NE(pipe, nullptr);
    std::string out;
    char buffer[4096];
    for (size_t n; (n = fread(buffer, 1, sizeof(buffer), pipe)) > 0;) out.append(buffer, n);
    const int exit = pclose(pipe);
    ASSERT_TRUE(WIFEXITED(exit) && WEXITSTATUS(exit) == 0) << out;
    EXPECT_GE(std::count(out.begin(), out.end(), '\n'), 3) << out;  // it moved while watched
    const std::string last = out.substr(out.rfind('\n', out.size() - 2) + 1);
    EXPECT_NE(last.find("executed  executed 27/27  downlinked 27  detected 27"), std::string::npos)
        << last;
  }
  const v1::Plan swept = WaitObserved(approved.plan().sequence(), 240000);
  ASSERT_EQ(swept.state(), "executed") << swept.rover_reason() << "\n" << ground_->process().Log();
  const v1::GroundStatus after_sweep = ground_->Sync();
  EXPECT_EQ(after_sweep.images(), 54);
  EXPECT_EQ(after_sweep.images_refused(), 0);
  // The detector may refuse a few images (shadows); never most of them.
  EXPECT_GE(after_sweep.samples(), 20);
  for (const v1::Model& model : after_sweep.models()) {
    EXPECT_EQ(model.sample_count(), after_sweep.samples()) << model.algorithm();
    if (model.algorithm() == "hips") {
      EXPECT_LT(model.residual_after(), model.residual_before());
    }
  }
  // Each model's residual at every calibration sample, for the calibration chart: one per
  // sample, in sample order, their RMS the model's (pixel fits; EPEC's is over the rows it kept).
  {
    v1::ModelResidualsList list;
    status = ground_->stub().GetModelResiduals(GroundHarness::As("val").get(),
                                               v1::ModelResidualsRequest(), &list);
    ASSERT_TRUE(status.ok()) << status.error_message();
    ASSERT_EQ(list.models_size(), after_sweep.models_size());
    for (const v1::ModelResiduals& m : list.models()) {
      SCOPED_TRACE(m.model().algorithm());
      ASSERT_EQ(m.samples_size(), after_sweep.samples());
      double sum = 0;
      int kept = 0;
      for (int k = 0; k < m.samples_size(); ++k) {
        if (k > 0) {
          EXPECT_GT(m.samples(k).sample_id(), m.samples(k - 1).sample_id());
        }
        EXPECT_EQ(m.samples(k).plan(), approved.plan().sequence());
        EXPECT_GE(m.samples(k).residual(), 0.0);
        if (m.samples(k).downweighted()) {
          EXPECT_FALSE(m.samples(k).reason().empty());
          if (m.model().residual_unit() == "mm") continue;
        }
        sum += m.samples(k).residual() * m.samples(k).residual();
        ++kept;
      }
      EXPECT_NEAR(std::sqrt(sum / kept), m.model().residual_after(),
                  1e-9 + 1e-9 * m.model().residual_after());
    }
    // Read in pages of 7 samples per model, the pages add up to the whole, in order.
    for (const v1::ModelResiduals& whole : list.models()) {
      SCOPED_TRACE(whole.model().algorithm());
      EXPECT_EQ(whole.total(), after_sweep.samples());
      EXPECT_EQ(whole.next_after_sample_id(), 0);
      v1::ModelResidualsRequest page;
      page.set_algorithm(whole.model().algorithm());
      page.set_limit(7);
      std::vector<int64_t> paged;
      for (int pages = 0; pages < 100; ++pages) {
        v1::ModelResidualsList one;
        status = ground_->stub().GetModelResiduals(GroundHarness::As("val").get(), page, &one);
        ASSERT_TRUE(status.ok()) << status.error_message();
        ASSERT_EQ(one.models_size(), 1);
        EXPECT_LE(one.models(0).samples_size(), 7);
        for (const auto& s : one.models(0).samples()) paged.push_back(s.sample_id());
        if (one.models(0).next_after_sample_id() == 0) break;
        page.set_after_sample_id(one.models(0).next_after_sample_id());
      }
      std::vector<int64_t> all;
      for (const auto& s : whole.samples()) all.push_back(s.sample_id());
      EXPECT_EQ(paged, all);
      page.set_after_sample_id(0);
      page.set_newest(true);
      v1::ModelResidualsList newest;
      ASSERT_TRUE(
          ground_->stub().GetModelResiduals(GroundHarness::As("val").get(), page, &newest).ok());
      ASSERT_EQ(newest.models(0).samples_size(), 7);
      EXPECT_EQ(newest.models(0).samples(6).sample_id(), all.back());
    }
    v1::ModelResidualsRequest too_many;
    too_many.set_limit(1001);
    status = ground_->stub().GetModelResiduals(GroundHarness::As("val").get(), too_many, &list);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(status.error_message().find("limit: 1001 is not in 1..1000"), std::string::npos)
        << status.error_message();
    v1::ModelResidualsRequest unknown;
    unknown.set_algorithm("nonesuch");
    status = ground_->stub().GetModelResiduals(GroundHarness::As("val").get(), unknown, &list);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND) << status.error_message();
    EXPECT_NE(status.error_message().find("nonesuch"), std::string::npos);
  }

  // Designation by stereo correlation on the last calibration pair: the right pixel found along
  // the epipolar curve is where the detector saw the fiducial.
  {
    auto truth_now = rover_->Truth();
    const Eigen::Vector3d p(truth_now.tool_x(), truth_now.tool_y(), truth_now.tool_z());
    const Eigen::Vector2d uv_left = *ProjectToPixel(truth.truth().left, p);
    const Eigen::Vector2d uv_right = *ProjectToPixel(truth.truth().right, p);
    v1::DesignateRequest request;
    request.set_name("plate on the last calibration pose");
    request.mutable_left()->set_u(uv_left.x());
    request.mutable_left()->set_v(uv_left.y());
    v1::Target matched;
    status = ground_->stub().Designate(GroundHarness::As("sam").get(), request, &matched);
    ASSERT_TRUE(status.ok()) << status.error_message();
    EXPECT_LT((Eigen::Vector2d(matched.right().u(), matched.right().v()) - uv_right).norm(), 1.0);
    EXPECT_GT(matched.correlation_score(), 0.8);
    EXPECT_EQ(matched.image_plan(), approved.plan().sequence());
  }

  // The science team designates a rock: its pixels in the (true) cameras' images.
  const Eigen::Vector3d p_rock_Rover(0.84, -0.13, 0.04);
  const v1::DesignateRequest designate =
      GroundHarness::PixelsOf("rock 1", truth.truth().left, truth.truth().right, p_rock_Rover);
  v1::Target rock;
  status = ground_->stub().Designate(GroundHarness::As("sam").get(), designate, &rock);
  ASSERT_TRUE(status.ok()) << status.error_message();

  const v1::ProposalList first = Propose(rock.id());
  ASSERT_EQ(first.proposals_size(), 5);  // flight, hips, epec, dhtune, joint
  const v1::Proposal* flight = Find(first, "flight");
  const v1::Proposal* hips = Find(first, "hips");
  ASSERT_TRUE(flight && hips);
  ASSERT_EQ(flight->q_rad_size(), 5) << flight->note();
  ASSERT_EQ(hips->q_rad_size(), 5) << hips->note();
  EXPECT_EQ(hips->online_samples(), 0);
  const Eigen::Map<const Eigen::VectorXd> q_flight(flight->q_rad().data(), 5);
  // Where the flight command would put the fiducial (the truth without trajectory errors).
  const double flight_true_mm = 1000 * (truth.Settle(q_flight).p_Rover - p_rock_Rover).norm();

  // Sol 2: HIPS.
  ASSERT_TRUE(rover_->AdvanceSol().ok());
  status = ground_->Approve("pat", hips->id(), 2, &approved);
  ASSERT_TRUE(status.ok()) << status.error_message();
  const v1::Plan moved = WaitObserved(approved.plan().sequence(), 60000);
  ASSERT_EQ(moved.state(), "executed") << moved.rover_reason();
  const double hips_true_mm = 1000 * (TrueTool() - p_rock_Rover).norm();
  ASSERT_GE(moved.achieved_px(), 0) << "the executed pose was not observed";
  std::cout << "flight " << flight_true_mm << " mm (predicted " << flight->predicted_residual_mm()
            << "), hips " << hips_true_mm << " mm (predicted " << hips->predicted_residual_mm()
            << ", seen " << moved.achieved_px() << " px)\n";
  EXPECT_LT(hips_true_mm, 0.5 * flight_true_mm);

  // Sol 3: the online form, with the executed pose as its one observation.
  const v1::ProposalList second = Propose(rock.id());
  const v1::Proposal* online = Find(second, "hips");
  ASSERT_TRUE(online != nullptr);
  EXPECT_EQ(online->online_samples(), 1);
  ASSERT_TRUE(rover_->AdvanceSol().ok());
  status = ground_->Approve("pat", online->id(), 3, &approved);
  ASSERT_TRUE(status.ok()) << status.error_message();
  const v1::Plan refined = WaitObserved(approved.plan().sequence(), 60000);
  ASSERT_EQ(refined.state(), "executed") << refined.rover_reason();
  const double online_true_mm = 1000 * (TrueTool() - p_rock_Rover).norm();
  std::cout << "hips online " << online_true_mm << " mm (seen " << refined.achieved_px()
            << " px)\n";
  EXPECT_LT(online_true_mm, hips_true_mm);
  EXPECT_LT(refined.achieved_px(), moved.achieved_px());

  // The history holds both proposals' decisions and the two plans; the audit log all of it.
  v1::TargetRequest request;
  request.set_target_id(rock.id());
  v1::TargetHistory history;
  ASSERT_TRUE(
      ground_->stub().GetTargetHistory(GroundHarness::As("val").get(), request, &history).ok());
  EXPECT_EQ(history.decisions_size(), 2);
  EXPECT_EQ(history.plans_size(), 2);
  EXPECT_EQ(history.proposals_size(), 10);
  EXPECT_EQ(history.total(), 10);
  // In pages of 5 proposals (one Propose each): each page holds the decisions and plans of its
  // own proposals, and the pages add up to the whole.
  request.set_limit(5);
  std::vector<int64_t> proposals, decided, planned;
  for (int pages = 0; pages < 10; ++pages) {
    v1::TargetHistory page;
    ASSERT_TRUE(
        ground_->stub().GetTargetHistory(GroundHarness::As("val").get(), request, &page).ok());
    EXPECT_EQ(page.total(), 10);
    EXPECT_LE(page.proposals_size(), 5);
    std::set<int64_t> own;
    for (const auto& p : page.proposals()) {
      own.insert(p.id());
      proposals.push_back(p.id());
    }
    for (const auto& d : page.decisions()) {
      EXPECT_TRUE(own.count(d.proposal_id())) << d.proposal_id();
      decided.push_back(d.proposal_id());
    }
    for (const auto& p : page.plans()) {
      EXPECT_TRUE(own.count(p.proposal_id())) << p.proposal_id();
      planned.push_back(p.proposal_id());
    }
    if (page.next_after_id() == 0) break;
    request.set_after_id(page.next_after_id());
  }
  std::vector<int64_t> whole;
  for (const auto& p : history.proposals()) whole.push_back(p.id());
  EXPECT_EQ(proposals, whole);
  EXPECT_EQ(decided.size(), 2u);
  EXPECT_EQ(planned.size(), 2u);
  EXPECT_NE(decided.front(), decided.back());  // one decision on each Propose's page
  request.set_after_id(0);
  request.set_newest(true);
  v1::TargetHistory newest;
  ASSERT_TRUE(
      ground_->stub().GetTargetHistory(GroundHarness::As("val").get(), request, &newest).ok());
  ASSERT_EQ(newest.proposals_size(), 5);
  EXPECT_EQ(newest.proposals(4).id(), whole.back());
  EXPECT_EQ(newest.plans_size(), 1);
  request.set_limit(201);
  const grpc::Status too_long =
      ground_->stub().GetTargetHistory(GroundHarness::As("val").get(), request, &newest);
  EXPECT_EQ(too_long.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(too_long.error_message().find("limit: 201 is not in 1..200"), std::string::npos)
      << too_long.error_message();
  v1::AuditLog audit;
  ASSERT_TRUE(ground_->stub().GetAudit(GroundHarness::As("val").get(), {}, &audit).ok());
  int approvals = 0;
  for (const auto& e : audit.entries()) approvals += e.action() == "approve";
  EXPECT_EQ(approvals, 3);
}

}  // namespace
}  // namespace vgm
