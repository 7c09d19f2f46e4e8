#include "vgm/server/ground.h"

#include <chrono>
#include <cstdio>
#include <iostream>

#include "vgm/camera/projection.h"
#include "vgm/common/clock.h"
#include "vgm/imaging/detect.h"
#include "vgm/io/text.h"
#include "vgm/rpc/plan_state_wire.h"
#include "vgm/stereo/epipolar_match.h"
#include "vgm/stereo/triangulate.h"

namespace vgm {
namespace {

Eigen::VectorXd ToVector(const v1::JointVector& q) {
  return Eigen::Map<const Eigen::VectorXd>(q.q_rad().data(), q.q_rad_size());
}

std::string Px(const Eigen::Vector2d& uv) {
  char text[64];
  std::snprintf(text, sizeof(text), "(%.2f, %.2f)", uv.x(), uv.y());
  return text;
}

// A downlinked image that did not arrive whole is fetched again this many times before it is
// kept as refused (the rover may have stored it damaged).
constexpr int kMaxImageAttempts = 3;
constexpr size_t kBatchRecords = 16;

}  // namespace

Ground::Ground(GroundConfig config, NominalSystem nominal, std::vector<Eigen::VectorXd> calibration,
               std::unique_ptr<GroundStore> store, SecretKey key)
    : config_(std::move(config)),
      nominal_(std::move(nominal)),
      calibration_(std::move(calibration)),
      store_(std::move(store)),
      key_(key),
      rover_stub_(v1::RoverService::NewStub(
          grpc::CreateChannel(config_.rover, grpc::InsecureChannelCredentials()))) {}

Ground::~Ground() { Shutdown(); }

Status Ground::Start() {
  VGM_ASSIGN_OR_RETURN(const auto stored, store_->CurrentModels());
  VGM_ASSIGN_OR_RETURN(const std::vector<StoredSample> samples, store_->Samples(0));
  for (const std::string& name : config_.algorithms) {
    const auto it = stored.find(name);
    if (it == stored.end()) continue;  // fitted by RefitIfNeeded below
    // The fits are deterministic: refitting the model's own samples reproduces it.
    std::vector<StoredSample> used;
    for (const StoredSample& s : samples) {
      if (s.id <= it->second.last_sample_id) used.push_back(s);
    }
    VGM_ASSIGN_OR_RETURN(auto algorithm, MakeAlgorithm(name));
    VGM_RETURN_IF_ERROR(algorithm->Fit(nominal_, SamplesOf(used), FitOptions{}).WithContext(name));
    auto fitted = std::make_shared<Fitted>();
    fitted->row = it->second;
    fitted->algorithm = std::move(algorithm);
    std::lock_guard lock(models_mutex_);
    models_[name] = std::move(fitted);
  }
  bool refit = false;
  VGM_RETURN_IF_ERROR(RefitIfNeeded(&refit));
  loop_ = std::thread([this] { Loop(); });
  return Status::Ok();
}

void Ground::Shutdown() {
  {
    std::lock_guard lock(loop_mutex_);
    stop_ = true;
  }
  loop_wake_.notify_all();
  if (loop_.joinable()) loop_.join();
}

void Ground::Loop() {
  while (true) {
    const StatusOr<SyncReport> report = Sync();
    if (!report.ok()) {
      std::cerr << "vgm-groundd: sync: " << report.status().message() << std::endl;
    } else if (report->records > 0 || report->refit) {
      std::cerr << "vgm-groundd: pulled " << report->records << " records (" << report->images
                << " images), observed " << report->poses_observed << " poses"
                << (report->refit ? ", refit the models" : "") << std::endl;
    }
    std::unique_lock lock(loop_mutex_);
    if (loop_wake_.wait_for(lock, std::chrono::milliseconds(config_.downlink.poll_ms),
                            [this] { return stop_; })) {
      return;
    }
  }
}

std::optional<GroundUser> Ground::Authenticate(const std::string& token) const {
  if (token.empty()) return std::nullopt;
  const std::string hash = Sha256Hex(token);
  for (const GroundUser& user : config_.users) {
    if (user.token_sha256 == hash) return user;
  }
  return std::nullopt;
}

RoverView Ground::rover() const {
  std::lock_guard lock(rover_mutex_);
  return rover_;
}

std::vector<StoredModel> Ground::models() const {
  std::lock_guard lock(models_mutex_);
  std::vector<StoredModel> out;
  for (const std::string& name : config_.algorithms) {
    if (auto it = models_.find(name); it != models_.end()) out.push_back(it->second->row);
  }
  return out;
}

void Ground::RefreshRoverStatus() {
  grpc::ClientContext context;
  context.set_deadline(DeadlineAfterMs(config_.rpc_timeout_ms));
  v1::RoverStatus status;
  const grpc::Status result = rover_stub_->GetStatus(&context, v1::StatusRequest(), &status);
  std::lock_guard lock(rover_mutex_);
  rover_.reachable = result.ok();
  if (!result.ok()) {
    rover_.last_error = "rover " + config_.rover + ": " + result.error_message();
    return;
  }
  rover_.sol = status.sol();
  rover_.highest_sequence = status.highest_sequence();
}

StatusOr<SyncReport> Ground::Sync() {
  std::lock_guard lock(sync_mutex_);
  SyncReport report;
  RefreshRoverStatus();
  Status pulled = Status::Ok();
  if (rover().reachable) pulled = Pull(&report);
  if (!pulled.ok()) {
    std::lock_guard rover_lock(rover_mutex_);
    rover_.last_error = pulled.message();
  }
  VGM_RETURN_IF_ERROR(Observe(&report));
  VGM_RETURN_IF_ERROR(RefitIfNeeded(&report.refit));
  if (rover().reachable) VGM_RETURN_IF_ERROR(UplinkPending());
  return report;
}

Status Ground::Pull(SyncReport* report) {
  VGM_ASSIGN_OR_RETURN(const uint64_t after, store_->DownlinkCursor());
  grpc::ClientContext context;
  context.set_deadline(DeadlineAfterMs(config_.downlink.timeout_ms));
  v1::DownlinkRequest request;
  request.set_after_cursor(after);
  request.set_chunk_bytes(static_cast<uint32_t>(config_.downlink.chunk_bytes));
  auto reader = rover_stub_->Downlink(&context, request);

  DownlinkBatch batch;
  batch.cursor = after;
  size_t pending = 0;
  auto commit = [&]() -> Status {
    if (pending == 0) return Status::Ok();
    VGM_RETURN_IF_ERROR(store_->StoreDownlink(batch));
    report->records += static_cast<int>(pending);
    report->images += static_cast<int>(batch.images.size());
    batch.images.clear();
    batch.readings.clear();
    batch.outcomes.clear();
    pending = 0;
    return Status::Ok();
  };
  struct Partial {
    uint64_t cursor = 0;
    v1::ImageChunk head;
    std::string data;
  };
  std::optional<Partial> partial;
  Status defect = Status::Ok();  // an image that must be fetched again: ends this pull
  // A damaged image: fetched again up to kMaxImageAttempts, then kept as refused.
  auto damaged = [&](const Partial& image, const std::string& reason) -> bool {
    if (++corrupt_attempts_[image.cursor] < kMaxImageAttempts) {
      defect = Internal("downlink record " + std::to_string(image.cursor) + ": " + reason +
                        "; fetching it again");
      return false;
    }
    GroundImage refused;
    refused.plan_sequence = image.head.plan_sequence();
    refused.pose_index = image.head.pose_index();
    refused.camera = image.head.camera();
    refused.cursor = image.cursor;
    refused.sha256 = image.head.sha256();
    refused.png = image.data;
    refused.ok = false;
    refused.reason = reason + " (after " + std::to_string(kMaxImageAttempts) + " downlinks)";
    refused.received_unix_ms = UnixMs();
    corrupt_attempts_.erase(image.cursor);
    batch.images.push_back(std::move(refused));
    batch.cursor = image.cursor;
    ++pending;
    return true;
  };

  v1::DownlinkRecord record;
  while (defect.ok() && reader->Read(&record)) {
    if (partial && (!record.has_image() || record.cursor() != partial->cursor)) {
      const std::string reason = "truncated: " + std::to_string(partial->data.size()) + " of " +
                                 std::to_string(partial->head.total_bytes()) + " bytes arrived";
      if (!damaged(*partial, reason)) break;
      partial.reset();
    }
    if (record.has_image()) {
      const v1::ImageChunk& chunk = record.image();
      if (!partial) partial = Partial{record.cursor(), chunk, ""};
      if (chunk.offset() != partial->data.size()) {
        if (!damaged(*partial, "chunk at offset " + std::to_string(chunk.offset()) + " after " +
                                   std::to_string(partial->data.size()) + " bytes")) {
          break;
        }
        partial.reset();
        continue;
      }
      partial->data += chunk.data();
      if (partial->data.size() < chunk.total_bytes()) continue;
      GroundImage image;
      image.plan_sequence = chunk.plan_sequence();
      image.pose_index = chunk.pose_index();
      image.camera = chunk.camera();
      image.cursor = record.cursor();
      image.sha256 = chunk.sha256();
      image.received_unix_ms = UnixMs();
      const std::string received = Sha256Hex(partial->data);
      if (partial->data.size() > chunk.total_bytes() || received != chunk.sha256()) {
        if (!damaged(*partial, "checksum mismatch: the rover stated " + chunk.sha256() +
                                   ", received " + received)) {
          break;
        }
        partial.reset();
        continue;
      }
      image.png = std::move(partial->data);
      partial.reset();
      if (image.camera != "left" && image.camera != "right") {
        image.ok = false;
        image.reason = "camera '" + image.camera + "' is neither left nor right";
        image.camera = "left";
      } else if (auto decoded = DecodePng(image.png, "downlinked image"); !decoded.ok()) {
        image.ok = false;  // arrived whole, so fetching it again cannot help
        image.reason = decoded.status().message();
      }
      batch.images.push_back(std::move(image));
    } else if (record.has_reading()) {
      const v1::JointReading& r = record.reading();
      batch.readings.push_back({r.plan_sequence(), r.pose_index(), ToVector(r.q_commanded()),
                                ToVector(r.q_measured()), r.unix_ms()});
    } else if (record.has_outcome()) {
      const v1::PlanRecord& o = record.outcome();
      const StatusOr<PlanState> state = rpc::FromWire(o);
      if (!state.ok()) {
        defect = state.status().WithContext("downlink record " + std::to_string(record.cursor()));
        break;
      }
      batch.outcomes.push_back({record.cursor(), o.sequence(), *state, o.reason(), o.poses_done(),
                                o.poses_total(), o.finished_unix_ms()});
    }
    batch.cursor = record.cursor();
    ++pending;
    if (pending >= kBatchRecords) VGM_RETURN_IF_ERROR(commit());
  }
  if (!defect.ok()) context.TryCancel();
  const grpc::Status finished = reader->Finish();
  // A stream cut inside an image commits everything before it; the image comes again.
  VGM_RETURN_IF_ERROR(commit());
  if (!defect.ok()) return defect;
  if (!finished.ok())
    return Internal("downlink from " + config_.rover + ": " + finished.error_message());
  return Status::Ok();
}

Status Ground::Observe(SyncReport* report) {
  constexpr int kPage = 8;
  const DhChain chain(nominal_.arm);
  while (true) {
    VGM_ASSIGN_OR_RETURN(const std::vector<PoseToObserve> poses, store_->PosesToObserve(kPage));
    for (const PoseToObserve& pose : poses) VGM_RETURN_IF_ERROR(ObservePose(chain, pose));
    report->poses_observed += static_cast<int>(poses.size());
    if (poses.size() < kPage) return Status::Ok();
  }
}

Status Ground::ObservePose(const DhChain& chain, const PoseToObserve& pose) {
  Observation o;
  o.plan_sequence = pose.plan_sequence;
  o.pose_index = pose.pose_index;
  o.left.image_id = pose.left.id;
  o.right.image_id = pose.right.id;
  const Eigen::VectorXd& q = pose.reading.q_measured;
  const bool joints_ok = q.size() == nominal_.arm.NumJoints();
  const Eigen::Vector3d p_kin_Rover = joints_ok ? chain.ToolPosition(q) : Eigen::Vector3d::Zero();
  const GroundImage* images[2] = {&pose.left, &pose.right};
  const CameraModel* cameras[2] = {&nominal_.left, &nominal_.right};
  DetectionRecord* detections[2] = {&o.left, &o.right};
  for (int k = 0; k < 2; ++k) {
    DetectionRecord& d = *detections[k];
    if (!joints_ok) {
      d.reason = "the joint reading has " + std::to_string(q.size()) + " joints, the arm " +
                 std::to_string(nominal_.arm.NumJoints());
      continue;
    }
    if (!images[k]->ok) {
      d.reason = "image refused: " + images[k]->reason;
      continue;
    }
    auto image = DecodePng(images[k]->png, "downlinked image");
    auto predicted = ProjectToPixel(*cameras[k], p_kin_Rover);
    if (!image.ok() || !predicted.ok()) {
      d.reason = (!image.ok() ? image.status() : predicted.status()).message();
      continue;
    }
    auto found = DetectFiducial(*image, {*predicted, config_.detector.radius_px});
    if (!found.ok()) {
      d.reason = found.status().message();
      continue;
    }
    d.found = true;
    d.uv = found->uv;
    d.confidence = found->confidence;
  }
  // Only the ground's own plans make samples: it knows what each pose was for.
  if (o.left.found && o.right.found && !pose.plan_kind.empty()) {
    StoredSample sample;
    sample.plan_sequence = pose.plan_sequence;
    sample.pose_index = pose.pose_index;
    sample.target_id = pose.plan_kind == "calibration" ? 0 : pose.target_id;
    sample.sample = {q, o.left.uv, o.right.uv};
    o.sample = sample;
    if (auto cv = MeasureCorrectionVector(nominal_, p_kin_Rover, o.left.uv, o.right.uv,
                                          FitOptions{}.sigma_px);
        cv.ok()) {
      o.correction = *cv;
    }
  }
  return store_->StoreObservation(o);
}

StatusOr<std::shared_ptr<const Ground::Fitted>> Ground::Fit(
    const std::string& name, const std::vector<StoredSample>& samples) {
  VGM_ASSIGN_OR_RETURN(auto algorithm, MakeAlgorithm(name));
  VGM_RETURN_IF_ERROR(
      algorithm->Fit(nominal_, SamplesOf(samples), FitOptions{}).WithContext(name + " fit"));
  // The model's standard files (docs/interfaces.md §5) go into the database with its report.
  StoredModel row;
  row.algorithm = name;
  row.sample_count = static_cast<int>(samples.size());
  row.last_sample_id = samples.empty() ? 0 : samples.back().id;
  row.files = algorithm->Files();
  row.report_json = row.files.at("fit.json");
  row.files.erase("fit.json");
  const FitReport& report = algorithm->report();
  row.residual_before = report.residual_before;
  row.residual_after = report.residual_after;
  row.residual_unit = report.residual_unit;
  VGM_ASSIGN_OR_RETURN(row.id, store_->InsertModel(row, "groundd"));
  auto fitted = std::make_shared<Fitted>();
  fitted->row = row;
  fitted->algorithm = std::move(algorithm);
  return std::shared_ptr<const Fitted>(std::move(fitted));
}

Status Ground::RefitIfNeeded(bool* refit) {
  // A sweep still running or still downlinking: refit once, when its last pose is in, rather
  // than after every pull (each refit is a model row and seconds of CPU).
  bool have_all = true;
  {
    std::lock_guard lock(models_mutex_);
    for (const std::string& name : config_.algorithms) have_all = have_all && models_.count(name);
  }
  if (have_all) {
    VGM_ASSIGN_OR_RETURN(const std::vector<GroundPlan> plans, store_->Plans());
    for (const GroundPlan& plan : plans) {
      if (plan.kind == "calibration" && !IsFinal(plan.state)) {
        return Status::Ok();
      }
    }
  }
  VGM_ASSIGN_OR_RETURN(const std::vector<StoredSample> samples, store_->Samples(0));
  const int64_t last = samples.empty() ? 0 : samples.back().id;
  for (const std::string& name : config_.algorithms) {
    {
      std::lock_guard lock(models_mutex_);
      auto it = models_.find(name);
      if (it != models_.end() && it->second->row.last_sample_id == last) continue;
    }
    VGM_ASSIGN_OR_RETURN(auto fitted, Fit(name, samples));
    std::lock_guard lock(models_mutex_);
    models_[name] = std::move(fitted);
    *refit = true;
  }
  return Status::Ok();
}

StatusOr<GroundTarget> Ground::Designate(const GroundUser& user, const DesignateArgs& args) {
  if (args.name.empty() || args.name.size() > 64) {
    return InvalidInput("name: a target needs a name of 1 to 64 characters");
  }
  GroundTarget target;
  target.name = args.name;
  target.designated_by = user.name;
  target.uv_left = args.uv_left;
  if (!nominal_.left.ContainsPixel(args.uv_left)) {
    return NoSolution("target '" + args.name + "': left pixel " + Px(args.uv_left) +
                      " is outside the left image (" + std::to_string(nominal_.left.width) + "x" +
                      std::to_string(nominal_.left.height) + ")");
  }
  if (args.uv_right) {
    target.uv_right = *args.uv_right;
    // The pair it was read from, when named, goes into the target's history; it must exist.
    if (args.image_plan != 0) {
      VGM_ASSIGN_OR_RETURN(auto image, store_->FindImage(args.image_plan, args.image_pose, "left"));
      if (!image) {
        return InvalidInput("image: plan " + std::to_string(args.image_plan) + " pose " +
                            std::to_string(args.image_pose) + " has no downlinked image");
      }
      target.image_plan = args.image_plan;
      target.image_pose = args.image_pose;
    }
  } else {
    std::pair<uint64_t, int> pair{args.image_plan, args.image_pose};
    if (args.image_plan == 0) {
      VGM_ASSIGN_OR_RETURN(auto newest, store_->NewestPair());
      if (!newest) return NoSolution("no downlinked stereo pair to match the left pixel in");
      pair = *newest;
    }
    const std::string where =
        "plan " + std::to_string(pair.first) + " pose " + std::to_string(pair.second);
    GrayImage images[2];
    const char* names[2] = {"left", "right"};
    for (int k = 0; k < 2; ++k) {
      VGM_ASSIGN_OR_RETURN(auto image, store_->FindImage(pair.first, pair.second, names[k]));
      if (!image) return InvalidInput(where + ": no " + std::string(names[k]) + " image");
      if (!image->ok) {
        return InvalidInput(where + ": the " + std::string(names[k]) + " image was refused (" +
                            image->reason + ")");
      }
      VGM_ASSIGN_OR_RETURN(images[k], DecodePng(image->png, where));
    }
    EpipolarMatchOptions options;
    options.range_min_m = config_.stereo_match.range_min_m;
    options.range_max_m = config_.stereo_match.range_max_m;
    options.half_window_px = config_.stereo_match.half_window_px;
    options.min_score = config_.stereo_match.min_score;
    options.min_margin = config_.stereo_match.min_margin;
    auto match = MatchAlongEpipolar(images[0], images[1], nominal_.left, nominal_.right,
                                    args.uv_left, options);
    if (!match.ok()) return match.status().WithContext("target '" + args.name + "' on " + where);
    target.uv_right = match->uv_right;
    target.correlation_score = match->score;
    target.image_plan = pair.first;
    target.image_pose = pair.second;
  }
  if (!nominal_.right.ContainsPixel(target.uv_right)) {
    return NoSolution("target '" + args.name + "': right pixel " + Px(target.uv_right) +
                      " is outside the right image");
  }
  auto point = Triangulate(nominal_.left, nominal_.right, target.uv_left, target.uv_right, 0.1);
  if (!point.ok()) return point.status().WithContext("target '" + args.name + "'");
  target.p_Rover = point->p_Rover;
  VGM_ASSIGN_OR_RETURN(target.id, store_->InsertTarget(target));
  return target;
}

StatusOr<std::vector<StoredProposal>> Ground::Propose(const GroundUser& user, int64_t target_id) {
  VGM_ASSIGN_OR_RETURN(const auto target, store_->FindTarget(target_id));
  if (!target) return InvalidInput("no target " + std::to_string(target_id));
  VGM_ASSIGN_OR_RETURN(const std::vector<StoredSample> observed, store_->Samples(target_id));
  const std::vector<Sample> online = SamplesOf(observed);
  std::vector<StoredProposal> proposals;
  for (const std::string& name : config_.algorithms) {
    std::shared_ptr<const Fitted> fitted;
    {
      std::lock_guard lock(models_mutex_);
      fitted = models_.at(name);
    }
    StoredProposal p;
    p.target_id = target_id;
    p.algorithm = name;
    p.model_id = fitted->row.id;
    p.online_samples = static_cast<int>(online.size());
    auto proposal = online.empty() ? fitted->algorithm->Propose(target->uv_left, target->uv_right)
                                   : fitted->algorithm->ProposeOnline(target->uv_left,
                                                                      target->uv_right, online);
    if (proposal.ok()) {
      p.q = proposal->q;
      p.predicted_residual_mm = proposal->predicted_residual_mm;
    } else {
      p.note = proposal.status().message();
    }
    proposals.push_back(std::move(p));
  }
  VGM_ASSIGN_OR_RETURN(const std::vector<int64_t> ids,
                       store_->InsertProposals(proposals, user.name));
  for (size_t i = 0; i < ids.size(); ++i) proposals[i].id = ids[i];
  return proposals;
}

StatusOr<GroundPlan> Ground::ApprovePlan(const GroundUser& user, const ApprovalRequest& request,
                                         const v1::PlanBody& command) {
  RefreshRoverStatus();
  const RoverView view = rover();
  if (view.reachable && request.sol < view.sol) {
    return InvalidInput("sol " + std::to_string(request.sol) + " has passed: the rover is in sol " +
                        std::to_string(view.sol));
  }
  if (request.reason.empty()) return InvalidInput("reason: an approval needs a reason");
  ApprovalRequest r = request;
  r.user = user.name;
  r.min_sequence = view.highest_sequence + 1;
  const int64_t lifetime_ms = config_.plan_lifetime_s * 1000;
  VGM_ASSIGN_OR_RETURN(
      GroundPlan plan,
      store_->Approve(r, [&](uint64_t sequence, const std::string& id) -> StatusOr<std::string> {
        v1::PlanBody body = command;
        body.set_sequence(sequence);
        body.set_sol(r.sol);
        body.set_expires_unix_ms(UnixMs() + lifetime_ms);
        body.set_plan_id(id);
        body.set_approved_by(user.name);
        return SignPlan(body, key_).SerializeAsString();
      }));
  Uplink(plan);
  VGM_ASSIGN_OR_RETURN(auto stored, store_->FindPlan(plan.sequence));
  VGM_CHECK(stored.has_value());
  return *stored;
}

StatusOr<GroundPlan> Ground::Approve(const GroundUser& user, int64_t proposal_id, int64_t sol,
                                     const std::string& reason) {
  VGM_ASSIGN_OR_RETURN(const auto proposal, store_->FindProposal(proposal_id));
  if (!proposal) return InvalidInput("no proposal " + std::to_string(proposal_id));
  v1::PlanBody command;
  for (int i = 0; i < proposal->q.size(); ++i) {
    command.mutable_move()->mutable_target()->add_q_rad(proposal->q[i]);
  }
  command.mutable_move()->set_capture(true);  // the downlinked pair measures what was achieved
  ApprovalRequest request;
  request.proposal_id = proposal_id;
  request.reason = reason;
  request.sol = sol;
  request.kind = "move";
  request.poses = 1;
  return ApprovePlan(user, request, command);
}

StatusOr<GroundPlan> Ground::ApproveCalibration(const GroundUser& user, int64_t sol,
                                                const std::string& reason) {
  v1::PlanBody command;
  for (const Eigen::VectorXd& q : calibration_) {
    v1::JointVector* pose = command.mutable_sweep()->add_poses();
    for (int i = 0; i < q.size(); ++i) pose->add_q_rad(q[i]);
  }
  ApprovalRequest request;
  request.reason = reason;
  request.sol = sol;
  request.kind = "calibration";
  request.poses = static_cast<int>(calibration_.size());
  return ApprovePlan(user, request, command);
}

Status Ground::Reject(const GroundUser& user, int64_t proposal_id, const std::string& reason) {
  if (reason.empty()) return InvalidInput("reason: a rejection needs a reason");
  return store_->Reject(proposal_id, user.name, reason);
}

void Ground::Uplink(const GroundPlan& plan) {
  // The approving call and the background sync may both try a fresh plan: one uplinks it, the
  // other finds it no longer "signed" (a second uplink would come back as a replay).
  std::lock_guard uplink_lock(uplink_mutex_);
  const auto current = store_->FindPlan(plan.sequence);
  if (!current.ok() || !current->has_value() || (*current)->state != PlanState::kSigned) return;
  v1::SignedPlan signed_plan;
  VGM_CHECK(signed_plan.ParseFromString(plan.signed_plan));  // the ground's own bytes
  grpc::ClientContext context;
  context.set_deadline(DeadlineAfterMs(config_.rpc_timeout_ms));
  v1::UplinkReply reply;
  const grpc::Status status = rover_stub_->UplinkPlan(&context, signed_plan, &reply);
  if (!status.ok()) {
    // Stays "signed": the next sync uplinks it again.
    std::lock_guard lock(rover_mutex_);
    rover_.last_error = "uplink of " + plan.plan_id + ": " + status.error_message();
    return;
  }
  StatusOr<PlanState> state = rpc::FromWire(reply.plan());
  // The rover already holds it (an earlier uplink whose reply was lost): its outcome comes
  // down with the downlink.
  if (reply.refusal() == v1::UPLINK_REFUSAL_REPLAY) state = PlanState::kUplinked;
  if (!state.ok()) {
    std::lock_guard lock(rover_mutex_);
    rover_.last_error = "uplink of " + plan.plan_id + ": " + state.status().message();
    return;
  }
  const Status stored = store_->UpdatePlanState(plan.sequence, *state, reply.plan().reason());
  if (!stored.ok()) std::cerr << "vgm-groundd: " << stored.message() << std::endl;
}

Status Ground::UplinkPending() {
  VGM_ASSIGN_OR_RETURN(const std::vector<GroundPlan> plans, store_->Plans());
  for (const GroundPlan& plan : plans) {
    if (plan.state == PlanState::kSigned) Uplink(plan);
  }
  return Status::Ok();
}

StatusOr<PlanView> Ground::View(const GroundPlan& plan) {
  PlanView view;
  view.plan = plan;
  view.plan.signed_plan.clear();
  if (plan.kind == "calibration") view.algorithm = "calibration";
  if (plan.proposal_id != 0) {
    VGM_ASSIGN_OR_RETURN(const auto proposal, store_->FindProposal(plan.proposal_id));
    if (proposal) {
      view.algorithm = proposal->algorithm;
      view.predicted_residual_mm = proposal->predicted_residual_mm;
    }
  }
  if (plan.kind != "move" || plan.target_id == 0) return view;
  VGM_ASSIGN_OR_RETURN(const auto target, store_->FindTarget(plan.target_id));
  VGM_ASSIGN_OR_RETURN(const auto sample, store_->SampleOf(plan.sequence, 0));
  if (!target || !sample) return view;
  view.achieved_px = 0.5 * ((sample->sample.uv_left - target->uv_left).norm() +
                            (sample->sample.uv_right - target->uv_right).norm());
  auto achieved = Triangulate(nominal_.left, nominal_.right, sample->sample.uv_left,
                              sample->sample.uv_right, 0.1);
  if (achieved.ok()) view.achieved_mm = 1000.0 * (achieved->p_Rover - target->p_Rover).norm();
  return view;
}

StatusOr<std::vector<PlanView>> Ground::Timeline() {
  VGM_ASSIGN_OR_RETURN(const std::vector<GroundPlan> plans, store_->Plans());
  std::vector<PlanView> views;
  for (const GroundPlan& plan : plans) {
    VGM_ASSIGN_OR_RETURN(PlanView view, View(plan));
    views.push_back(std::move(view));
  }
  return views;
}

}  // namespace vgm
