// The ground's link to the rover (vgm.v1.RoverService) behind an interface, so that each of the
// ground's parts can be tested in process against a scripted rover; main.cc connects the gRPC
// one. And RoverWatch: what the ground last heard from the rover, shared by the parts.
#pragma once

#include <grpcpp/security/credentials.h>

#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include "vgm/common/status.h"
#include "vgm/v1/rover.pb.h"

namespace vgm {

class RoverLink {
 public:
  virtual ~RoverLink() = default;
  virtual const std::string& address() const = 0;
  virtual StatusOr<v1::RoverStatus> GetStatus() = 0;
  virtual StatusOr<v1::UplinkReply> Uplink(const v1::SignedPlan& plan) = 0;
  // Streams the records after `after_cursor` to `visit` until the stream ends, or until visit
  // returns false (the stream is then cancelled and the result is Ok). A broken stream is an
  // error naming the rover.
  virtual Status Downlink(uint64_t after_cursor, uint32_t chunk_bytes,
                          const std::function<bool(const v1::DownlinkRecord&)>& visit) = 0;
};

// Over gRPC with `credentials` (vgm/rpc/tls.h); every call carries a deadline (the downlink
// its own, longer one).
std::unique_ptr<RoverLink> ConnectRoverLink(const std::string& address,
                                            std::shared_ptr<grpc::ChannelCredentials> credentials,
                                            int rpc_timeout_ms, int downlink_timeout_ms);

struct RoverView {
  bool reachable = false;
  int64_t sol = 0;
  uint64_t highest_sequence = 0;
  std::string last_error;
};

// Thread-safe.
class RoverWatch {
 public:
  // Asks the rover for its status now.
  void Refresh(RoverLink& link);
  void NoteError(const std::string& error);
  RoverView view() const;

 private:
  mutable std::mutex mutex_;
  RoverView view_;
};

}  // namespace vgm
