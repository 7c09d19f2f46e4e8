#include "rover_service.h"

#include "vgm/plan/plan_signing.h"
#include "vgm/rpc/downlink_limits.h"
#include "vgm/rpc/grpc_status.h"

namespace vgm {
grpc::Status RoverServiceImpl::UplinkPlan(grpc::ServerContext*, const v1::SignedPlan* request,
                                          v1::UplinkReply* reply) {
  *reply = rover_->Uplink(*request);
  return grpc::Status::OK;
}

grpc::Status RoverServiceImpl::GetStatus(grpc::ServerContext*, const v1::StatusRequest*,
                                         v1::RoverStatus* reply) {
  *reply = rover_->GetStatus();
  return grpc::Status::OK;
}

grpc::Status RoverServiceImpl::AdvanceSol(grpc::ServerContext*,
                                          const v1::AdvanceSolRequest* request,
                                          v1::RoverStatus* reply) {
  StatusOr<v1::RoverStatus> status = rover_->AdvanceSol(request->sols());
  if (!status.ok()) return ToGrpc(status.status());
  *reply = std::move(*status);
  return grpc::Status::OK;
}

grpc::Status RoverServiceImpl::Downlink(grpc::ServerContext* context,
                                        const v1::DownlinkRequest* request,
                                        grpc::ServerWriter<v1::DownlinkRecord>* writer) {
  const uint32_t chunk =
      request->chunk_bytes() != 0 ? request->chunk_bytes() : rover_->chunk_bytes();
  if (chunk < rpc::kMinChunkBytes || chunk > rpc::kMaxChunkBytes) {
    return {grpc::StatusCode::INVALID_ARGUMENT, "chunk_bytes: " + std::to_string(chunk) +
                                                    " is outside [" +
                                                    std::to_string(rpc::kMinChunkBytes) + ", " +
                                                    std::to_string(rpc::kMaxChunkBytes) + "]"};
  }
  uint64_t cursor = request->after_cursor();
  uint32_t remaining = request->max_records();
  // Pages of records, so a long backlog is never held in memory at once.
  constexpr uint32_t kPage = 16;
  while (!context->IsCancelled()) {
    const uint32_t page = remaining == 0 ? kPage : std::min(kPage, remaining);
    StatusOr<std::vector<OutboxRecord>> records = rover_->OutboxAfter(cursor, page);
    if (!records.ok()) return ToGrpc(records.status());
    if (records->empty()) break;
    for (const OutboxRecord& record : *records) {
      v1::DownlinkRecord out;
      out.set_cursor(record.cursor);
      if (record.kind == "image") {
        v1::ImageChunk* image = out.mutable_image();
        image->set_plan_sequence(record.plan_sequence);
        image->set_pose_index(record.pose_index);
        image->set_camera(record.camera);
        image->set_total_bytes(record.payload.size());
        image->set_sha256(Sha256Hex(record.payload));
        for (size_t offset = 0; offset < record.payload.size() || offset == 0; offset += chunk) {
          image->set_offset(offset);
          image->set_data(record.payload.substr(offset, chunk));
          if (!writer->Write(out)) return {grpc::StatusCode::CANCELLED, "downlink cut short"};
          if (record.payload.empty()) break;
        }
      } else {
        const bool parsed = record.kind == "outcome"
                                ? out.mutable_outcome()->ParseFromString(record.payload)
                                : out.mutable_reading()->ParseFromString(record.payload);
        VGM_CHECK(parsed);  // the daemon wrote these bytes itself
        if (!writer->Write(out)) return {grpc::StatusCode::CANCELLED, "downlink cut short"};
      }
      cursor = record.cursor;
    }
    if (remaining != 0) {
      remaining -= static_cast<uint32_t>(records->size());
      if (remaining == 0) break;
    }
  }
  return grpc::Status::OK;
}

}  // namespace vgm
