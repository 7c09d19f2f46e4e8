// The ground server's engine: pulls the rover's downlink into ground.db, runs the detector on
// every downlinked stereo pair, turns detections into samples and correction vectors, refits
// every configured algorithm when calibration samples arrive, proposes a joint command per
// algorithm for each designated target, and turns a planner's approval into a signed plan that
// it uplinks. The gRPC adapter (ground_service.h) checks identities and roles; this class
// checks everything else.
#pragma once

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "vgm/algorithms/algorithm.h"
#include "vgm/plan/plan_signing.h"
#include "vgm/server/config.h"
#include "vgm/storage/ground_store.h"
#include "vgm/v1/rover.grpc.pb.h"

namespace vgm {

struct DesignateArgs {
  std::string name;
  Eigen::Vector2d uv_left = Eigen::Vector2d::Zero();
  std::optional<Eigen::Vector2d> uv_right;  // absent: matched in the stereo pair
  uint64_t image_plan = 0;                  // 0: the newest downlinked pair
  int image_pose = 0;
};

// What the ground last heard from the rover.
struct RoverView {
  bool reachable = false;
  int64_t sol = 0;
  uint64_t highest_sequence = 0;
  std::string last_error;
};

// A plan as people read it: the stored plan with what the downlink showed.
struct PlanView {
  GroundPlan plan;
  std::string algorithm;
  double predicted_residual_mm = -1;
  double achieved_px = -1;  // mean image distance of the detected fiducial from the target
  double achieved_mm = -1;  // their triangulated distance (nominal cameras)
};

struct SyncReport {
  int records = 0;
  int images = 0;
  int poses_observed = 0;
  bool refit = false;
};

class Ground {
 public:
  Ground(GroundConfig config, NominalSystem nominal, std::vector<Eigen::VectorXd> calibration,
         std::unique_ptr<GroundStore> store, SecretKey key);
  ~Ground();

  // Fits (or reloads) the models, then pulls from the rover every poll_ms in the background.
  Status Start();
  void Shutdown();

  std::optional<GroundUser> Authenticate(const std::string& token) const;

  StatusOr<GroundTarget> Designate(const GroundUser& user, const DesignateArgs& args);
  StatusOr<std::vector<StoredProposal>> Propose(const GroundUser& user, int64_t target_id);
  StatusOr<GroundPlan> Approve(const GroundUser& user, int64_t proposal_id, int64_t sol,
                               const std::string& reason);
  StatusOr<GroundPlan> ApproveCalibration(const GroundUser& user, int64_t sol,
                                          const std::string& reason);
  Status Reject(const GroundUser& user, int64_t proposal_id, const std::string& reason);
  // Pulls the downlink, observes, refits and retries uplinks now (the background loop's step).
  StatusOr<SyncReport> Sync();

  StatusOr<std::vector<PlanView>> Timeline();
  StatusOr<PlanView> View(const GroundPlan& plan);
  RoverView rover() const;
  std::vector<StoredModel> models() const;
  GroundStore& store() { return *store_; }

 private:
  struct Fitted {
    StoredModel row;
    std::unique_ptr<VgmAlgorithm> algorithm;
  };

  Status Pull(SyncReport* report);
  Status Observe(SyncReport* report);
  Status ObservePose(const DhChain& chain, const PoseToObserve& pose);
  Status RefitIfNeeded(bool* refit);
  StatusOr<std::shared_ptr<const Fitted>> Fit(const std::string& name,
                                              const std::vector<StoredSample>& samples);
  void RefreshRoverStatus();
  Status UplinkPending();
  void Uplink(const GroundPlan& plan);
  StatusOr<GroundPlan> ApprovePlan(const GroundUser& user, const ApprovalRequest& request,
                                   const v1::PlanBody& command);
  void Loop();

  const GroundConfig config_;
  const NominalSystem nominal_;
  const std::vector<Eigen::VectorXd> calibration_;
  std::unique_ptr<GroundStore> store_;
  const SecretKey key_;
  std::unique_ptr<v1::RoverService::Stub> rover_stub_;

  mutable std::mutex models_mutex_;
  std::map<std::string, std::shared_ptr<const Fitted>> models_;

  mutable std::mutex rover_mutex_;
  RoverView rover_;

  std::mutex sync_mutex_;                     // one pull at a time
  std::mutex uplink_mutex_;                   // one uplink at a time
  std::map<uint64_t, int> corrupt_attempts_;  // by cursor: checksum mismatches seen

  std::mutex loop_mutex_;
  std::condition_variable loop_wake_;
  bool stop_ = false;
  std::thread loop_;
};

}  // namespace vgm
