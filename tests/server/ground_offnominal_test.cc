// Off-nominal ground operations: roles, races, stale and impossible proposals, damaged
// downlinks and a killed server. A scripted rover (a real RoverService on loopback) serves
// exactly the downlink each test needs; the stale-proposal test uses the real rover side.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <atomic>
#include <barrier>
#include <random>
#include <thread>

#include "support/ground_harness.h"
#include "support/rover_harness.h"
#include "support/sqlite_query.h"
#include "vgm/arm/dh_chain.h"
#include "vgm/camera/projection.h"
#include "vgm/imaging/image.h"
#include "vgm/io/dataset.h"
#include "vgm/io/text.h"

namespace vgm {
namespace {

using testing::GroundHarness;

// A rover that serves a scripted downlink and accepts every uplink.
class ScriptedRover final : public v1::RoverService::Service {
 public:
  ScriptedRover() {
    grpc::ServerBuilder builder;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port_);
    builder.RegisterService(this);
    server_ = builder.BuildAndStart();
    VGM_CHECK(server_ != nullptr && port_ != 0);
  }
  ~ScriptedRover() override { server_->Shutdown(std::chrono::system_clock::now()); }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }

  // One pose: its joint reading and both images, as the daemon would record them.
  void AddPose(uint64_t plan, int pose, const std::string& left_png, const std::string& right_png) {
    std::lock_guard lock(mutex_);
    v1::DownlinkRecord reading;
    reading.set_cursor(++cursor_);
    reading.mutable_reading()->set_plan_sequence(plan);
    reading.mutable_reading()->set_pose_index(pose);
    for (int j = 0; j < 5; ++j) reading.mutable_reading()->mutable_q_measured()->add_q_rad(0.1);
    records_.push_back({reading});
    for (const auto& [camera, png] : {std::pair{"left", left_png}, std::pair{"right", right_png}}) {
      std::vector<v1::DownlinkRecord> chunks;
      ++cursor_;
      for (size_t offset = 0; offset < png.size(); offset += 1024) {
        v1::DownlinkRecord record;
        record.set_cursor(cursor_);
        v1::ImageChunk* chunk = record.mutable_image();
        chunk->set_plan_sequence(plan);
        chunk->set_pose_index(pose);
        chunk->set_camera(camera);
        chunk->set_total_bytes(png.size());
        chunk->set_offset(offset);
        chunk->set_data(png.substr(offset, 1024));
        chunk->set_sha256(Sha256Hex(png));
        chunks.push_back(record);
      }
      records_.push_back(chunks);
    }
  }
  uint64_t last_cursor() const { return cursor_; }
  // Every time it is sent, one byte of this record's image is flipped in transit.
  void CorruptInTransit(uint64_t cursor) { corrupt_ = cursor; }
  // The first downlink that reaches this record stops after its first chunk.
  void CutOnceInside(uint64_t cursor) { cut_ = cursor; }
  void set_delay_ms(int ms) { delay_ms_ = ms; }
  int downlinks() const { return downlinks_; }
  int uplinks() const { return uplinks_; }
  // Every uplink's body, by sequence, in arrival order.
  std::map<uint64_t, std::vector<std::string>> uplinked() {
    std::lock_guard lock(mutex_);
    return uplinked_;
  }

  grpc::Status GetStatus(grpc::ServerContext*, const v1::StatusRequest*,
                         v1::RoverStatus* reply) override {
    reply->set_sol(1);
    reply->set_manual_sol_clock(true);
    return grpc::Status::OK;
  }
  grpc::Status UplinkPlan(grpc::ServerContext*, const v1::SignedPlan* plan,
                          v1::UplinkReply* reply) override {
    ++uplinks_;
    v1::PlanBody body;
    body.ParseFromString(plan->body());
    {
      std::lock_guard lock(mutex_);
      uplinked_[body.sequence()].push_back(plan->body());
    }
    reply->mutable_plan()->set_sequence(body.sequence());
    reply->mutable_plan()->set_state(v1::PLAN_STATE_PENDING);
    return grpc::Status::OK;
  }
  grpc::Status Downlink(grpc::ServerContext* context, const v1::DownlinkRequest* request,
                        grpc::ServerWriter<v1::DownlinkRecord>* writer) override {
    ++downlinks_;
    std::vector<std::vector<v1::DownlinkRecord>> records;
    {
      std::lock_guard lock(mutex_);
      records = records_;
    }
    for (const auto& group : records) {
      if (group.front().cursor() <= request->after_cursor()) continue;
      for (v1::DownlinkRecord record : group) {
        if (context->IsCancelled()) return grpc::Status::CANCELLED;
        if (record.cursor() == corrupt_ && record.image().offset() == 0) {
          (*record.mutable_image()->mutable_data())[100] ^= 0x55;
        }
        if (delay_ms_ > 0) std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms_));
        if (!writer->Write(record)) return grpc::Status::CANCELLED;
        if (record.cursor() == cut_) {
          cut_ = 0;
          return grpc::Status::OK;  // a pass that ended mid-image
        }
      }
    }
    return grpc::Status::OK;
  }

 private:
  int port_ = 0;
  std::unique_ptr<grpc::Server> server_;
  std::mutex mutex_;
  std::vector<std::vector<v1::DownlinkRecord>> records_;  // each record with all its chunks
  std::map<uint64_t, std::vector<std::string>> uplinked_;
  uint64_t cursor_ = 0;
  std::atomic<uint64_t> corrupt_{0}, cut_{0};
  std::atomic<int> delay_ms_{0}, downlinks_{0}, uplinks_{0};
};

// A PNG of noise, big enough for several chunks.
std::string NoisePng(uint64_t seed) {
  GrayImage image(64, 48, 8);
  std::mt19937_64 rng(seed);
  for (auto& p : image.pixels) p = static_cast<uint16_t>(rng() % 256);
  return EncodePng(image);
}

class GroundOffNominal : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::path(::testing::TempDir()) /
           ("vgm_ground_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    nominal_ = *ReadNominalSystem(std::string(VGM_SOURCE_DIR) + "/data/testbed");
    keys_ = GenerateKeyPair();
    ground_ = std::make_unique<GroundHarness>(dir_, keys_);
    ground_->WriteGrid({0.87}, {-0.10}, {0.04});
  }
  void StartGround(int poll_ms = 3600000) {
    nlohmann::json config = ground_->Config(rover_.address());
    config["downlink"]["poll_ms"] = poll_ms;
    // The races and conflicts here use many sols; the window itself is the planner test's.
    config["approval_window_sols"] = 1000;
    ASSERT_EQ(ground_->Start(config), "");
  }
  v1::DesignateRequest Pixels(const std::string& name, const Eigen::Vector3d& p_Rover) const {
    return GroundHarness::PixelsOf(name, nominal_.left, nominal_.right, p_Rover);
  }
  grpc::Status Designate(const std::string& user, const v1::DesignateRequest& request,
                         v1::Target* target) {
    return ground_->stub().Designate(GroundHarness::As(user).get(), request, target);
  }
  v1::ProposalList Propose(int64_t target_id) {
    grpc::Status status;
    v1::ProposalList reply = ground_->Propose(target_id, &status);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return reply;
  }
  grpc::Status Approve(const std::string& user, int64_t proposal, int64_t sol) {
    return ground_->Approve(user, proposal, sol);
  }
  // Runs vgmctl; its exit code, stdout in *out.
  int Vgmctl(const std::string& args, std::string* out) {
    const std::string command = std::string(VGMCTL_BINARY) + " --server " + ground_->address() +
                                " " + args + " 2>/dev/null";
    FILE* pipe = popen(command.c_str(), "r");
    char buffer[4096];
    size_t n = 0;
    out->clear();
    while ((n = fread(buffer, 1, sizeof(buffer), pipe)) > 0) out->append(buffer, n);
    const int status = pclose(pipe);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  std::filesystem::path dir_;
  NominalSystem nominal_;
  KeyPair keys_;
  ScriptedRover rover_;
  std::unique_ptr<GroundHarness> ground_;
};

TEST_F(GroundOffNominal, EachRoleDoesOnlyItsPart) {
  ASSERT_NO_FATAL_FAILURE(StartGround());
  const v1::DesignateRequest rock = Pixels("rock", {0.87, -0.10, 0.04});
  v1::Target target;
  EXPECT_EQ(Designate("pat", rock, &target).error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(Designate("val", rock, &target).error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(Designate("not-a-token", rock, &target).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  ASSERT_TRUE(Designate("sam", rock, &target).ok());
  const v1::ProposalList proposals = Propose(target.id());
  ASSERT_EQ(proposals.proposals_size(), 5);
  const grpc::Status science = Approve("sam", proposals.proposals(1).id(), 2);
  EXPECT_EQ(science.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_NE(science.error_message().find("planner only"), std::string::npos)
      << science.error_message();
  EXPECT_EQ(rover_.uplinks(), 0);

  // Through vgmctl: the exit code for a refused role, and JSON a tool can read.
  std::string out;
  EXPECT_EQ(Vgmctl("--no-such-option status", &out), 2);  // bad usage is 2, as in every vgm tool
  EXPECT_EQ(Vgmctl("--token token-val-viewer watch 0", &out), 2);  // no plan has sequence 0
  EXPECT_EQ(Vgmctl("--token token-pat-planner calibrate --reason x", &out), 2);  // no --sol
  EXPECT_EQ(Vgmctl("--token token-sam-science approve " +
                       std::to_string(proposals.proposals(1).id()) + " --sol 2 --reason x",
                   &out),
            5);
  ASSERT_EQ(
      Vgmctl("--token token-val-viewer --json proposals " + std::to_string(target.id()), &out), 0);
  const auto listed = nlohmann::json::parse(out);
  EXPECT_EQ(listed.at("proposals").size(), 5u);
  EXPECT_EQ(listed["proposals"][0]["status"], "open");
  ASSERT_EQ(Vgmctl("--token token-val-viewer proposals " + std::to_string(target.id()), &out), 0);
  EXPECT_NE(out.find("hips"), std::string::npos);
  EXPECT_EQ(Vgmctl("--token token-sam-science designate x --left '3;4'", &out), 2);
  EXPECT_EQ(Vgmctl("--token token-sam-science designate x --left 3,4 --image 0:1", &out), 2);
  EXPECT_EQ(Vgmctl("--token token-sam-science designate x --left -40,4 --right 3,4", &out), 3);

  v1::AuditLog audit;
  ASSERT_TRUE(ground_->stub().GetAudit(GroundHarness::As("val").get(), {}, &audit).ok());
  int denied = 0;
  for (const auto& e : audit.entries()) denied += e.action() == "denied";
  EXPECT_EQ(denied, 4);  // pat and val designating, sam approving twice
}

// `vgm-groundd CONFIG --backup FILE` while the server runs and science keeps designating: the copy
// passes integrity_check and holds the targets designated before it began; a second backup to
// the same file is refused, not written over.
TEST_F(GroundOffNominal, AnOnlineBackupWhileTheServerWritesIsCompleteAndChecked) {
  ASSERT_NO_FATAL_FAILURE(StartGround());
  v1::Target target;
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(
        Designate("sam", Pixels("before " + std::to_string(i), {0.87, -0.10, 0.04}), &target).ok());
  }
  std::atomic<bool> stop{false};
  std::atomic<int> during{0};
  std::thread science([&] {
    while (!stop) {
      const auto rock = Pixels("during " + std::to_string(during.load()), {0.87, -0.10, 0.04});
      if (Designate("sam", rock, &target).ok()) ++during;
    }
  });
  while (during < 3) std::this_thread::yield();
  const std::string copy = (dir_ / "backup.db").string();
  const std::string command =
      std::string(VGM_GROUNDD_BINARY) + " " + (dir_ / "ground.json").string() + " --backup " + copy;
  const int first =
      std::system((command + " > " + (dir_ / "backup.log").string() + " 2>&1").c_str());
  const int second =
      std::system((command + " > " + (dir_ / "again.log").string() + " 2>&1").c_str());
  stop = true;
  science.join();
  ASSERT_EQ(first, 0) << ReadFile((dir_ / "backup.log").string()).value_or("");
  EXPECT_NE(ReadFile((dir_ / "backup.log").string()).value_or("").find("integrity ok"),
            std::string::npos);
  EXPECT_EQ(WEXITSTATUS(second), 2);
  EXPECT_NE(ReadFile((dir_ / "again.log").string()).value_or("").find("exists"), std::string::npos);

  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2(copy.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  auto scalar = [db](const char* sql) {
    sqlite3_stmt* s = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db, sql, -1, &s, nullptr), SQLITE_OK);
    EXPECT_EQ(sqlite3_step(s), SQLITE_ROW);
    std::string value(reinterpret_cast<const char*>(sqlite3_column_text(s, 0)));
    sqlite3_finalize(s);
    return value;
  };
  EXPECT_EQ(scalar("PRAGMA integrity_check"), "ok");
  EXPECT_EQ(scalar("SELECT COUNT(*) FROM targets WHERE name LIKE 'before %'"), "5");
  const int copied_during =
      std::stoi(scalar("SELECT COUNT(*) FROM targets WHERE name LIKE 'during %'"));
  EXPECT_GE(copied_during, 3);
  EXPECT_LE(copied_during, during.load());
  sqlite3_close(db);
}

// One identity's flood is refused with RESOURCE_EXHAUSTED once its minute's calls are used, and
// names when to try again; another identity is served meanwhile.
TEST_F(GroundOffNominal, AUsersCallsBeyondTheirBudgetAreRefusedOthersAreServed) {
  nlohmann::json config = ground_->Config(rover_.address());
  config["calls_per_minute_per_user"] = 20;
  ASSERT_EQ(ground_->Start(config), "");
  int served = 0;
  grpc::Status last;
  for (int i = 0; i < 30; ++i) {
    v1::TargetList targets;
    last = ground_->stub().ListTargets(GroundHarness::As("val").get(), {}, &targets);
    served += last.ok();
  }
  EXPECT_EQ(served, 20);
  EXPECT_EQ(last.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(last.error_message().find("try again in"), std::string::npos) << last.error_message();
  v1::TargetList targets;
  EXPECT_TRUE(ground_->stub().ListTargets(GroundHarness::As("sam").get(), {}, &targets).ok());
}

TEST_F(GroundOffNominal, TwoPlannersApprovingTheSameSolExactlyOneWins) {
  ASSERT_NO_FATAL_FAILURE(StartGround());
  v1::Target target;
  ASSERT_TRUE(Designate("sam", Pixels("rock", {0.87, -0.10, 0.04}), &target).ok());
  for (int round = 0; round < 4; ++round) {
    const v1::ProposalList proposals = Propose(target.id());
    const int64_t sol = 10 + round;
    grpc::Status results[2];
    std::barrier start(2);
    std::thread pat([&] {
      start.arrive_and_wait();
      results[0] = Approve("pat", proposals.proposals(1).id(), sol);
    });
    std::thread quinn([&] {
      start.arrive_and_wait();
      results[1] = Approve("quinn", proposals.proposals(3).id(), sol);
    });
    pat.join();
    quinn.join();
    EXPECT_NE(results[0].ok(), results[1].ok()) << "round " << round;
    const grpc::Status& lost = results[0].ok() ? results[1] : results[0];
    EXPECT_EQ(lost.error_code(), grpc::StatusCode::ABORTED);
    EXPECT_NE(lost.error_message().find("sol " + std::to_string(sol) + " already has plan"),
              std::string::npos)
        << lost.error_message();
  }
  EXPECT_EQ(rover_.uplinks(), 4);
  v1::Timeline timeline;
  ASSERT_TRUE(ground_->stub().GetTimeline(GroundHarness::As("val").get(), {}, &timeline).ok());
  EXPECT_EQ(timeline.plans_size(), 4);
  EXPECT_EQ(timeline.next_after_sequence(), 0u);  // a short page is the last
}

// The timeline and the target list grow with the mission: each is read in pages, each page
// names the key of the next and how many there are; a page beyond 1000 is refused, not cut.
TEST_F(GroundOffNominal, TheTimelineAndTheTargetsAreReadInPages) {
  ASSERT_NO_FATAL_FAILURE(StartGround());
  std::vector<int64_t> ids;
  for (int k = 0; k < 5; ++k) {
    v1::Target target;
    ASSERT_TRUE(Designate("sam",
                          Pixels("paged rock " + std::to_string(k), {0.80 + 0.02 * k, -0.10, 0.04}),
                          &target)
                    .ok());
    ids.push_back(target.id());
  }
  const auto list = [&](int64_t after, int limit, bool newest, v1::TargetList* out) {
    v1::ListTargetsRequest request;
    request.set_after_id(after);
    request.set_limit(limit);
    request.set_newest(newest);
    return ground_->stub().ListTargets(GroundHarness::As("val").get(), request, out);
  };
  v1::TargetList first, second, newest;
  ASSERT_TRUE(list(0, 3, false, &first).ok());
  ASSERT_EQ(first.targets_size(), 3);
  EXPECT_EQ(first.total(), 5);
  EXPECT_EQ(first.next_after_id(), ids[2]);
  ASSERT_TRUE(list(first.next_after_id(), 3, false, &second).ok());
  ASSERT_EQ(second.targets_size(), 2);
  EXPECT_EQ(second.targets(0).id(), ids[3]);
  EXPECT_EQ(second.next_after_id(), 0);
  ASSERT_TRUE(list(0, 2, true, &newest).ok());
  ASSERT_EQ(newest.targets_size(), 2);
  EXPECT_EQ(newest.targets(0).id(), ids[3]);  // in id order within the page
  EXPECT_EQ(newest.targets(1).id(), ids[4]);
  v1::TargetList refused;
  const grpc::Status too_many = list(0, 1001, false, &refused);
  EXPECT_EQ(too_many.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(too_many.error_message().find("limit: 1001 is not in 1..1000"), std::string::npos)
      << too_many.error_message();

  for (int k = 0; k < 2; ++k) {
    const v1::ProposalList proposals = Propose(ids[static_cast<size_t>(k)]);
    ASSERT_TRUE(Approve("pat", proposals.proposals(1).id(), 2 - k).ok()) << k;
  }
  // A target's proposals (one per algorithm each time it is proposed) are paged the same way.
  v1::ListProposalsRequest proposals_of;
  proposals_of.set_target_id(ids[0]);
  proposals_of.set_limit(2);
  v1::ProposalList listed;
  ASSERT_TRUE(
      ground_->stub().ListProposals(GroundHarness::As("val").get(), proposals_of, &listed).ok());
  ASSERT_EQ(listed.proposals_size(), 2);
  EXPECT_EQ(listed.next_after_id(), listed.proposals(1).id());
  proposals_of.set_newest(true);
  proposals_of.set_limit(1);
  v1::ProposalList newest_proposal;
  ASSERT_TRUE(ground_->stub()
                  .ListProposals(GroundHarness::As("val").get(), proposals_of, &newest_proposal)
                  .ok());
  ASSERT_EQ(newest_proposal.proposals_size(), 1);
  EXPECT_GT(newest_proposal.proposals(0).id(), listed.proposals(1).id());
  EXPECT_EQ(newest_proposal.next_after_id(), 0);
  proposals_of.set_limit(1001);
  EXPECT_EQ(ground_->stub()
                .ListProposals(GroundHarness::As("val").get(), proposals_of, &listed)
                .error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);

  v1::TimelineRequest one;
  one.set_limit(1);
  v1::Timeline page;
  ASSERT_TRUE(ground_->stub().GetTimeline(GroundHarness::As("val").get(), one, &page).ok());
  ASSERT_EQ(page.plans_size(), 1);
  EXPECT_EQ(page.total(), 2);
  EXPECT_EQ(page.plans(0).sol(), 2);  // by sequence: the first approved, for the later sol
  one.set_after_sequence(page.next_after_sequence());
  ASSERT_TRUE(ground_->stub().GetTimeline(GroundHarness::As("val").get(), one, &page).ok());
  ASSERT_EQ(page.plans_size(), 1);
  EXPECT_EQ(page.plans(0).sol(), 1);
  std::string out;  // vgmctl reads the same pages and says how to get the next
  ASSERT_EQ(Vgmctl("--token token-val-viewer targets --limit 3", &out), 0);
  EXPECT_NE(out.find("(more: vgmctl targets --after " + std::to_string(ids[2]) + ")"),
            std::string::npos)
      << out;
  ASSERT_EQ(Vgmctl("--token token-val-viewer timeline --newest --limit 1", &out), 0);
  EXPECT_NE(out.find("2 plans"), std::string::npos) << out;
  EXPECT_EQ(out.find("(more:"), std::string::npos) << out;
  EXPECT_EQ(Vgmctl("--token token-val-viewer timeline --limit 1001", &out), 2);
  one.set_after_sequence(uint64_t{1} << 63);
  const grpc::Status beyond =
      ground_->stub().GetTimeline(GroundHarness::As("val").get(), one, &page);
  EXPECT_EQ(beyond.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << beyond.error_message();
}

TEST_F(GroundOffNominal, TargetsOutOfViewOrReachAreRefusedClearly) {
  ASSERT_NO_FATAL_FAILURE(StartGround());
  v1::DesignateRequest outside = Pixels("off the image", {0.87, -0.10, 0.04});
  outside.mutable_left()->set_u(-5);
  v1::Target target;
  grpc::Status status = Designate("sam", outside, &target);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_NE(status.error_message().find("outside the left image"), std::string::npos);

  v1::DesignateRequest unmatched = outside;
  unmatched.mutable_left()->set_u(500);
  unmatched.clear_right();
  status = Designate("sam", unmatched, &target);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_NE(status.error_message().find("no downlinked stereo pair"), std::string::npos);

  v1::DesignateRequest on_missing_pair = Pixels("on a pair never downlinked", {0.87, -0.10, 0.04});
  on_missing_pair.set_image_plan(99);
  status = Designate("sam", on_missing_pair, &target);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_NE(status.error_message().find("plan 99 pose 0 has no downlinked image"),
            std::string::npos)
      << status.error_message();

  // A pair whose rays miss each other (200 px apart in v): not one point, whatever it would
  // triangulate to.
  v1::DesignateRequest apart = Pixels("two different points", {0.87, -0.10, 0.04});
  apart.mutable_right()->set_v(apart.right().v() > 240 ? apart.right().v() - 200
                                                       : apart.right().v() + 200);
  status = Designate("sam", apart, &target);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_NE(status.error_message().find("the left and right pixels are not of one point"),
            std::string::npos)
      << status.error_message();
  // A missing left pixel is refused, not read as (0, 0).
  v1::DesignateRequest no_left = Pixels("no left pixel", {0.87, -0.10, 0.04});
  no_left.clear_left();
  status = Designate("sam", no_left, &target);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status.error_message(), "left: the target's left pixel is required");
  // Names that would print like another's, or differ from one only in case.
  ASSERT_TRUE(Designate("sam", Pixels("rock 1", {0.87, -0.10, 0.04}), &target).ok());
  for (const std::string& name : {std::string("rock 1\0 decoy", 13),
                                  std::string("rock 1\xe2\x80\x8b"), std::string("Rock 1")}) {
    status = Designate("sam", Pixels(name, {0.87, -0.10, 0.04}), &target);
    EXPECT_FALSE(status.ok()) << name;
    EXPECT_TRUE(status.error_code() == grpc::StatusCode::INVALID_ARGUMENT ||
                status.error_code() == grpc::StatusCode::ABORTED)
        << status.error_message();
  }
  EXPECT_NE(status.error_message().find("'Rock 1' is taken by target"), std::string::npos)
      << status.error_message();

  // In view, three metres out: no algorithm can reach it, and it cannot be approved.
  const Eigen::Vector3d c = 0.5 * (nominal_.left.c + nominal_.right.c);
  const Eigen::Vector3d far = c + 3.0 * (nominal_.left.a + nominal_.right.a).normalized();
  ASSERT_TRUE(Designate("sam", Pixels("far rock", far), &target).ok());
  const v1::ProposalList proposals = Propose(target.id());
  ASSERT_EQ(proposals.proposals_size(), 5);
  for (const v1::Proposal& p : proposals.proposals()) {
    EXPECT_EQ(p.q_rad_size(), 0) << p.algorithm();
    EXPECT_NE(p.note().find("reach"), std::string::npos) << p.algorithm() << ": " << p.note();
  }
  status = Approve("pat", proposals.proposals(1).id(), 3);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::ABORTED);
  EXPECT_NE(status.error_message().find("no joint command"), std::string::npos);
  EXPECT_EQ(rover_.uplinks(), 0);
}

TEST_F(GroundOffNominal, DamagedImagesAreRefetchedThenRefusedAndNothingElseIsLost) {
  // Cursors: pose k's reading is 3k + 1, its left image 3k + 2, its right 3k + 3.
  for (int pose = 0; pose < 4; ++pose) {
    // pose 2's left image arrives whole (its checksum matches) but is no PNG.
    rover_.AddPose(7, pose, pose == 2 ? std::string(3000, 'x') : NoisePng(2 * pose),
                   NoisePng(2 * pose + 1));
  }
  rover_.CutOnceInside(5);      // the first pass ends inside pose 1's left image
  rover_.CorruptInTransit(12);  // pose 3's right image, damaged on every pass
  ASSERT_NO_FATAL_FAILURE(StartGround());
  v1::GroundStatus status;
  for (int i = 0; i < 10 && status.downlink_cursor() != rover_.last_cursor(); ++i) {
    status = ground_->Sync();
  }
  EXPECT_EQ(status.downlink_cursor(), rover_.last_cursor());
  EXPECT_EQ(status.images(), 8);
  EXPECT_EQ(status.images_refused(), 2);
  EXPECT_GE(rover_.downlinks(), 4);  // the cut pass, then three tries of the damaged image
  v1::AuditLog audit;
  ASSERT_TRUE(ground_->stub().GetAudit(GroundHarness::As("val").get(), {}, &audit).ok());
  std::string refused;
  for (const auto& e : audit.entries()) {
    if (e.action() == "image refused") refused += e.detail() + "\n";
  }
  EXPECT_NE(refused.find("plan 7 pose 3 right: checksum mismatch"), std::string::npos) << refused;
  EXPECT_NE(refused.find("plan 7 pose 2 left: "), std::string::npos) << refused;
  EXPECT_EQ(refused.find("pose 1"), std::string::npos) << refused;  // the cut image came again
}

TEST_F(GroundOffNominal, KilledDuringIngestLosesNothingAndDuplicatesNothing) {
  constexpr int kPoses = 60;
  for (int pose = 0; pose < kPoses; ++pose)
    rover_.AddPose(9, pose, NoisePng(pose), NoisePng(pose + 1000));
  rover_.set_delay_ms(15);
  ASSERT_NO_FATAL_FAILURE(StartGround(100));
  v1::GroundStatus status;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (status.images() < 20 && std::chrono::steady_clock::now() < deadline) {
    ground_->stub().GetStatus(GroundHarness::As("val").get(), {}, &status);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_GE(status.images(), 20);
  ASSERT_LT(status.images(), 2 * kPoses) << "ingest finished before the kill";
  ground_->process().Kill(SIGKILL);

  rover_.set_delay_ms(0);
  ASSERT_NO_FATAL_FAILURE(StartGround());
  for (int i = 0; i < 5 && status.downlink_cursor() != rover_.last_cursor(); ++i) {
    status = ground_->Sync();
  }
  EXPECT_EQ(status.downlink_cursor(), rover_.last_cursor());
  EXPECT_EQ(status.images(), 2 * kPoses);
  EXPECT_EQ(status.images_refused(), 0);
  ground_->process().Signal(SIGTERM);
  ASSERT_EQ(ground_->process().Wait(10000), 0);

  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((dir_ / "ground.db").c_str(), &db), SQLITE_OK);
  auto count = [&](const char* sql) {
    sqlite3_stmt* s = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db, sql, -1, &s, nullptr), SQLITE_OK);
    EXPECT_EQ(sqlite3_step(s), SQLITE_ROW);
    const int n = sqlite3_column_int(s, 0);
    sqlite3_finalize(s);
    return n;
  };
  EXPECT_EQ(count("SELECT COUNT(*) FROM images"), 2 * kPoses);
  EXPECT_EQ(count("SELECT COUNT(DISTINCT sha256) FROM images"), 2 * kPoses);
  EXPECT_EQ(count("SELECT COUNT(*) FROM readings"), kPoses);
  // Every downlinked pose went through the detector exactly once.
  EXPECT_EQ(count("SELECT COUNT(*) FROM detections"), 2 * kPoses);
  sqlite3_close(db);
}

// vgm-groundd killed -9 at seeded random moments while a planner approves moves and a long
// downlink is ingested, and restarted each time. After every restart: each approval the planner
// was told succeeded is in the timeline with its sol, no sol has two live plans, and every
// sequence the rover received is the ground's plan for that sol, always the same signed bytes
// (a sequence is never reused for another plan). At the end, once synced: every image, reading
// and detection exactly once, every plan uplinked and approved by exactly one decision, and the
// database passes integrity_check. ctest: 20 kills; VGM_GROUND_KILLS=N for more
// (`bash deploy/fault_injection.sh` runs 200).
TEST_F(GroundOffNominal, KilledAtRandomMomentsAcrossApprovalAndIngestLosesAndRepeatsNothing) {
  const char* kills_env = std::getenv("VGM_GROUND_KILLS");
  const int kills = kills_env ? std::atoi(kills_env) : 20;
  ASSERT_GT(kills, 0);
  // Each round the rover has five more poses to downlink (of a plan the ground never made), so
  // that every kill lands while an ingest may be in progress.
  constexpr int kPosesPerRound = 5;
  int poses = 0;
  const auto more_downlink = [&] {
    for (int k = 0; k < kPosesPerRound; ++k, ++poses) {
      rover_.AddPose(1000000, poses, NoisePng(poses), NoisePng(poses + 100000));
    }
  };
  rover_.set_delay_ms(3);
  std::mt19937 rng(20261217);
  std::mutex mutex;
  std::map<uint64_t, int64_t> acknowledged;  // sequence -> sol
  int64_t next_sol = 2;
  int killed_mid_approval = 0, killed_mid_ingest = 0;

  const auto check = [&](const std::string& when) {
    std::map<uint64_t, v1::Plan> plans;
    v1::TimelineRequest page;
    page.set_limit(1000);
    while (true) {
      v1::Timeline timeline;
      const grpc::Status read =
          ground_->stub().GetTimeline(GroundHarness::As("val").get(), page, &timeline);
      ASSERT_TRUE(read.ok()) << when << ": " << read.error_message();
      for (const v1::Plan& p : timeline.plans()) plans[p.sequence()] = p;
      if (timeline.next_after_sequence() == 0) break;
      page.set_after_sequence(timeline.next_after_sequence());
    }
    std::map<int64_t, int> live_per_sol;
    for (const auto& [sequence, p] : plans) live_per_sol[p.sol()] += p.state() != "rejected";
    for (const auto& [sol, live] : live_per_sol) EXPECT_LE(live, 1) << when << ": sol " << sol;
    for (const auto& [sequence, sol] : acknowledged) {
      ASSERT_TRUE(plans.count(sequence)) << when << ": acknowledged plan " << sequence << " lost";
      EXPECT_EQ(plans.at(sequence).sol(), sol) << when;
    }
    for (const auto& [sequence, bodies] : rover_.uplinked()) {
      ASSERT_TRUE(plans.count(sequence))
          << when << ": the rover has plan " << sequence << ", the ground does not";
      v1::PlanBody body;
      ASSERT_TRUE(body.ParseFromString(bodies.front()));
      EXPECT_EQ(body.sol(), plans.at(sequence).sol()) << when;
      for (const std::string& again : bodies) {
        EXPECT_EQ(again, bodies.front()) << when << ": sequence " << sequence << " reused";
      }
    }
  };

  for (int round = 0; round < kills; ++round) {
    more_downlink();
    ASSERT_NO_FATAL_FAILURE(StartGround(50));
    ASSERT_NO_FATAL_FAILURE(check("after restart " + std::to_string(round)));
    // Three targets with proposals first: the kill is aimed at the approvals and the ingest.
    std::vector<int64_t> proposals;
    for (int k = 0; k < 3; ++k) {
      v1::Target target;
      const std::string name = "kill " + std::to_string(round) + " rock " + std::to_string(k);
      ASSERT_TRUE(Designate("sam", Pixels(name, {0.80 + 0.03 * k, -0.12, 0.03}), &target).ok());
      const v1::ProposalList listed = Propose(target.id());
      for (const v1::Proposal& p : listed.proposals()) {
        if (p.q_rad_size() > 0) {
          proposals.push_back(p.id());
          break;
        }
      }
    }
    ASSERT_EQ(proposals.size(), 3u);
    std::atomic<bool> dead{false};
    std::thread planner([&] {
      for (int64_t id : proposals) {
        if (dead) return;
        int64_t sol = 0;
        {
          std::lock_guard lock(mutex);
          sol = next_sol++;
        }
        v1::DecideRequest decide;
        decide.set_proposal_id(id);
        decide.set_approve(true);
        decide.set_sol(sol);
        decide.set_reason("fault injection");
        v1::DecideReply reply;
        const grpc::Status approved =
            ground_->stub().Decide(GroundHarness::As("pat", 5000).get(), decide, &reply);
        std::lock_guard lock(mutex);
        if (approved.ok()) {
          acknowledged[reply.plan().sequence()] = sol;
        } else if (dead) {
          ++killed_mid_approval;  // the outcome is the database's: checked after the restart
        }
      }
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(rng() % 80));
    v1::GroundStatus before;  // how far the ingest had come (a cheap call; not the kill's aim)
    (void)ground_->stub().GetStatus(GroundHarness::As("val", 1000).get(), {}, &before);
    if (before.downlink_cursor() < rover_.last_cursor()) ++killed_mid_ingest;
    dead = true;
    ground_->process().Kill(SIGKILL);
    planner.join();
  }

  ASSERT_NO_FATAL_FAILURE(StartGround(50));
  rover_.set_delay_ms(0);
  v1::GroundStatus status;
  for (int i = 0; i < 10 && status.downlink_cursor() != rover_.last_cursor(); ++i) {
    status = ground_->Sync();
  }
  ASSERT_EQ(status.downlink_cursor(), rover_.last_cursor());
  (void)ground_->Sync();  // the last uplinks
  ASSERT_NO_FATAL_FAILURE(check("at the end"));
  ground_->process().Signal(SIGTERM);
  ASSERT_EQ(ground_->process().Wait(10000), 0);

  const auto scalar = [&](const char* sql) { return testing::QueryText(dir_ / "ground.db", sql); };
  EXPECT_EQ(scalar("PRAGMA integrity_check"), "ok");
  EXPECT_EQ(std::stoi(scalar("SELECT COUNT(*) FROM images")), 2 * poses);
  EXPECT_EQ(std::stoi(scalar("SELECT COUNT(DISTINCT sha256) FROM images")), 2 * poses);
  EXPECT_EQ(std::stoi(scalar("SELECT COUNT(*) FROM readings")), poses);
  EXPECT_EQ(std::stoi(scalar("SELECT COUNT(*) FROM detections")), 2 * poses);
  const int plans = std::stoi(scalar("SELECT COUNT(*) FROM plans"));
  EXPECT_GE(plans, static_cast<int>(acknowledged.size()));
  EXPECT_EQ(std::stoi(scalar("SELECT COUNT(*) FROM plans p WHERE (SELECT COUNT(*) FROM decisions "
                             "d WHERE d.proposal_id = p.proposal_id AND d.approve = 1) != 1")),
            0);
  EXPECT_EQ(std::stoi(scalar("SELECT COUNT(*) FROM plans WHERE state = 'signed'")), 0)
      << "a plan never uplinked";
  EXPECT_EQ(rover_.uplinked().size(), static_cast<size_t>(plans));
  std::printf(
      "%d kills: %zu approvals acknowledged, %d plans, %d approvals cut by the kill, %d kills "
      "with the downlink not yet all ingested, %d poses\n",
      kills, acknowledged.size(), plans, killed_mid_approval, killed_mid_ingest, poses);
}

// A refit between proposing and approving makes the proposal stale. The real rover side runs a
// four-pose calibration sweep in between.
TEST(GroundStale, ApprovalAfterARefitIsRefused) {
  testing::RoverHarness rover(std::filesystem::path(::testing::TempDir()) /
                              ("vgm_ground_stale_" + std::to_string(::getpid())));
  ASSERT_EQ(rover.StartTestbed({.joint_speed = 4.0}), "");
  ASSERT_EQ(rover.StartRoverd(rover.Config()), "");
  GroundHarness ground(rover.dir(), rover.keys());
  ground.WriteGrid({0.81, 0.93}, {-0.16, -0.04}, {0.04});
  ASSERT_EQ(ground.Start(ground.Config(rover.rover_address())), "");

  const NominalSystem& nominal = rover.nominal();
  const v1::DesignateRequest designate =
      GroundHarness::PixelsOf("rock", nominal.left, nominal.right, {0.87, -0.10, 0.04});
  v1::Target target;
  ASSERT_TRUE(ground.stub().Designate(GroundHarness::As("sam").get(), designate, &target).ok());
  grpc::Status proposed;
  const v1::ProposalList before = ground.Propose(target.id(), &proposed);
  ASSERT_TRUE(proposed.ok()) << proposed.error_message();

  v1::CalibrationRequest calibrate;
  calibrate.set_sol(1);
  calibrate.set_reason("refit");
  v1::DecideReply reply;
  ASSERT_TRUE(
      ground.stub().PlanCalibration(GroundHarness::As("pat").get(), calibrate, &reply).ok());
  v1::GroundStatus status;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (std::chrono::steady_clock::now() < deadline &&
         (status.models_size() == 0 || status.models(1).sample_count() == 0)) {
    status = ground.Sync();
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  ASSERT_GT(status.models(1).sample_count(), 0) << ground.process().Log();

  const grpc::Status stale = ground.Approve("pat", before.proposals(1).id(), 2);
  EXPECT_EQ(stale.error_code(), grpc::StatusCode::ABORTED);
  EXPECT_NE(stale.error_message().find("stale"), std::string::npos) << stale.error_message();
  v1::ListProposalsRequest list;
  list.set_target_id(target.id());
  v1::ProposalList listed;
  ASSERT_TRUE(ground.stub().ListProposals(GroundHarness::As("val").get(), list, &listed).ok());
  EXPECT_EQ(listed.proposals(1).status(), "stale");
}

}  // namespace
}  // namespace vgm
