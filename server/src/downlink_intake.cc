#include "vgm/server/downlink_intake.h"

#include <cstdlib>
#include <optional>

#include "vgm/common/clock.h"
#include "vgm/imaging/image.h"
#include "vgm/plan/plan_signing.h"
#include "vgm/rpc/plan_state_wire.h"

namespace vgm {
namespace {

Eigen::VectorXd ToVector(const v1::JointVector& q) {
  return Eigen::Map<const Eigen::VectorXd>(q.q_rad().data(), q.q_rad_size());
}

constexpr size_t kBatchRecords = 16;

}  // namespace

DownlinkIntake::DownlinkIntake(DownlinkRepository* downlink, RoverLink* link,
                               GroundConfig::Downlink config)
    : downlink_(downlink), link_(link), config_(config) {}

Status DownlinkIntake::Pull(Pulled* pulled) {
  VGM_ASSIGN_OR_RETURN(const uint64_t after, downlink_->DownlinkCursor());

  DownlinkBatch batch;
  batch.cursor = after;
  size_t pending = 0;
  auto commit = [&]() -> Status {
    if (pending == 0) return Status::Ok();
    VGM_RETURN_IF_ERROR(downlink_->StoreDownlink(batch));
    pulled->records += static_cast<int>(pending);
    pulled->images += static_cast<int>(batch.images.size());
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
    if (++damaged_attempts_[image.cursor] < kMaxImageAttempts) {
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
    damaged_attempts_.erase(image.cursor);
    batch.images.push_back(std::move(refused));
    batch.cursor = image.cursor;
    ++pending;
    return true;
  };

  Status committed = Status::Ok();
  // One record; false ends the pull (a damaged image, an unknown state, a refused commit).
  auto take = [&](const v1::DownlinkRecord& record) -> bool {
    if (partial && (!record.has_image() || record.cursor() != partial->cursor)) {
      const std::string reason = "truncated: " + std::to_string(partial->data.size()) + " of " +
                                 std::to_string(partial->head.total_bytes()) + " bytes arrived";
      if (!damaged(*partial, reason)) return false;
      partial.reset();
    }
    if (record.has_image()) {
      const v1::ImageChunk& chunk = record.image();
      if (!partial) partial = Partial{record.cursor(), chunk, ""};
      if (chunk.offset() != partial->data.size()) {
        if (!damaged(*partial, "chunk at offset " + std::to_string(chunk.offset()) + " after " +
                                   std::to_string(partial->data.size()) + " bytes")) {
          return false;
        }
        partial.reset();
        return true;
      }
      partial->data += chunk.data();
      if (partial->data.size() < chunk.total_bytes()) return true;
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
          return false;
        }
        partial.reset();
        return true;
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
      Eigen::VectorXd approach(r.approach_size());
      std::string bad;
      if (r.approach_size() != 0 && r.approach_size() != r.q_measured().q_rad_size()) {
        bad = std::to_string(r.approach_size()) + " approach values for " +
              std::to_string(r.q_measured().q_rad_size()) + " joints";
      }
      for (int i = 0; i < r.approach_size(); ++i) {
        approach[i] = r.approach(i);
        if (bad.empty() && std::abs(r.approach(i)) > 1) {
          bad = "approach " + std::to_string(i + 1) + " is " + std::to_string(r.approach(i)) +
                ", not -1, 0 or 1";
        }
      }
      if (!bad.empty()) {
        defect = InvalidInput("downlink record " + std::to_string(record.cursor()) +
                              ", the reading of plan " + std::to_string(r.plan_sequence()) +
                              " pose " + std::to_string(r.pose_index()) + ": " + bad);
        return false;
      }
      batch.readings.push_back({r.plan_sequence(), r.pose_index(), ToVector(r.q_commanded()),
                                ToVector(r.q_measured()), r.unix_ms(), approach});
    } else if (record.has_outcome()) {
      const v1::PlanRecord& o = record.outcome();
      const StatusOr<PlanState> state = rpc::FromWire(o);
      if (!state.ok()) {
        defect = state.status().WithContext("downlink record " + std::to_string(record.cursor()));
        return false;
      }
      batch.outcomes.push_back({record.cursor(), o.sequence(), *state, o.reason(), o.poses_done(),
                                o.poses_total(), o.finished_unix_ms()});
    }
    batch.cursor = record.cursor();
    ++pending;
    if (pending >= kBatchRecords) committed = commit();
    return committed.ok();
  };
  const Status streamed = link_->Downlink(after, static_cast<uint32_t>(config_.chunk_bytes), take);
  VGM_RETURN_IF_ERROR(committed);
  // A stream cut inside an image commits everything before it; the image comes again.
  VGM_RETURN_IF_ERROR(commit());
  VGM_RETURN_IF_ERROR(defect);
  return streamed;
}

}  // namespace vgm
