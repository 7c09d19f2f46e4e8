// The review client's connection to vgm-groundd: one blocking call per RPC, each with the user's
// token and a deadline. The window never calls these on its own thread: it runs them on a worker
// (RunAsync) and gets the reply back on the GUI thread.
#pragma once

#include <grpcpp/grpcpp.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vgm/v1/ground.grpc.pb.h"

namespace vgm::review {

template <typename T>
struct Reply {
  T value{};
  grpc::Status status;
  bool ok() const { return status.ok(); }
};

// What a person reads for a failed call: an unreachable server and a missed deadline are said
// as such, with the address; the server's own refusals (a race lost, a stale proposal) verbatim.
std::string Describe(const grpc::Status& status, const std::string& address);

class GroundApi {
 public:
  // credentials: MakeChannelCredentials (vgm/rpc/tls.h); plaintext by default (tests, loopback).
  GroundApi(
      std::string address, std::string token, int timeout_ms,
      std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials());

  const std::string& address() const { return address_; }
  int timeout_ms() const { return timeout_ms_; }

  Reply<v1::GroundStatus> Status();
  Reply<v1::GroundStatus> Sync();
  Reply<v1::TargetList> Targets(const v1::ListTargetsRequest& page);
  // A target with its newest `newest` proposals, their decisions and plans.
  Reply<v1::TargetHistory> History(int64_t target_id, int newest);
  // The target's newest kProposalsRead proposals: the newest of each algorithm among them.
  static constexpr int kProposalsRead = 200;
  Reply<v1::ProposalList> Proposals(int64_t target_id);
  Reply<v1::ProposalList> Propose(int64_t target_id);
  Reply<v1::StereoMatch> Match(double u, double v, uint64_t image_plan, int image_pose);
  Reply<v1::Target> Designate(const std::string& name, double ul, double vl,
                              std::optional<std::pair<double, double>> right, uint64_t image_plan,
                              int image_pose);
  Reply<v1::DecideReply> Decide(int64_t proposal_id, bool approve, int64_t sol,
                                const std::string& reason);
  Reply<v1::DecideReply> Calibrate(int64_t sol, const std::string& reason);
  Reply<v1::DecideReply> Withdraw(uint64_t sequence, const std::string& reason);
  Reply<v1::Timeline> Timeline(const v1::TimelineRequest& page);
  Reply<v1::AuditLog> AuditNewest(int limit);
  // Every current model's residual at each of its newest `newest` calibration samples.
  Reply<v1::ModelResidualsList> ModelResiduals(int newest);
  // Every image record of one plan, page by page; the newest `limit` of every plan's.
  Reply<std::vector<v1::ImageInfo>> Images(uint64_t plan);
  Reply<std::vector<v1::ImageInfo>> NewestImages(int limit);
  // One stored PNG, reassembled from its chunks (offsets checked, at most kMaxImageBytes).
  static constexpr size_t kMaxImageBytes = size_t{256} << 20;
  Reply<std::string> FetchImage(uint64_t plan, int pose, const std::string& camera);

 private:
  std::unique_ptr<grpc::ClientContext> Context() const;
  // One unary call with the token and the deadline.
  template <typename Request, typename Response>
  Reply<Response> Call(grpc::Status (v1::GroundService::Stub::*method)(grpc::ClientContext*,
                                                                       const Request&, Response*),
                       const Request& request) {
    Reply<Response> r;
    r.status = (stub_.get()->*method)(Context().get(), request, &r.value);
    return r;
  }

  std::string address_;
  std::string token_;
  int timeout_ms_;
  std::unique_ptr<v1::GroundService::Stub> stub_;
};

}  // namespace vgm::review
