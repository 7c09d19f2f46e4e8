// A scripted rover for in-process tests of the ground's parts: a status, the uplink replies to
// give, and the downlink records to stream.
#pragma once

#include <deque>
#include <vector>

#include "vgm/server/rover_link.h"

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

}  // namespace vgm::testing
