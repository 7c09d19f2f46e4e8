// For in-process tests of the ground's parts: a scripted rover (a status, the uplink replies to
// give, the downlink records to stream) and a fresh ground.db per test.
#pragma once

#include <gtest/gtest.h>

#include <deque>
#include <filesystem>
#include <vector>

#include "vgm/server/rover_link.h"
#include "vgm/storage/ground_store.h"

namespace vgm::testing {

class FakeRoverLink final : public RoverLink {
 public:
  const std::string& address() const override { return address_; }
  StatusOr<v1::RoverStatus> GetStatus() override {
    if (!reachable) return Internal("rover fake: unreachable");
    return status;
  }
  StatusOr<v1::UplinkReply> Uplink(const v1::SignedPlan& plan) override {
    uplinked.push_back(plan);
    if (!reachable) return Internal("rover fake: unreachable");
    if (!replies.empty()) {
      v1::UplinkReply reply = replies.front();
      replies.pop_front();
      return reply;
    }
    v1::UplinkReply reply;
    reply.mutable_plan()->set_state(v1::PLAN_STATE_PENDING);
    return reply;
  }
  Status Downlink(uint64_t after_cursor, uint32_t,
                  const std::function<bool(const v1::DownlinkRecord&)>& visit) override {
    ++downlinks;
    for (const v1::DownlinkRecord& record : records) {
      if (record.cursor() > after_cursor && !visit(record)) return Status::Ok();
    }
    return Status::Ok();
  }

  bool reachable = true;
  v1::RoverStatus status;
  std::deque<v1::UplinkReply> replies;      // then PENDING
  std::vector<v1::DownlinkRecord> records;  // in cursor order
  std::vector<v1::SignedPlan> uplinked;
  int downlinks = 0;

 private:
  std::string address_ = "fake-rover";
};

// A new, empty ground.db named for the running test.
inline std::unique_ptr<GroundStore> FreshGroundStore() {
  const std::string path =
      ::testing::TempDir() + "/ground_" +
      ::testing::UnitTest::GetInstance()->current_test_info()->test_suite_name() + "_" +
      ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".db";
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path + suffix);
  auto store = GroundStore::Open(path);
  EXPECT_TRUE(store.ok()) << store.status().message();
  return store.ok() ? std::move(*store) : nullptr;
}

}  // namespace vgm::testing
