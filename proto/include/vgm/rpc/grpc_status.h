// vgm Status <-> grpc::Status at the service edges, one mapping for every service and client.
#pragma once

#include <grpcpp/grpcpp.h>

#include "vgm/common/status.h"

namespace vgm {

inline grpc::Status ToGrpc(const Status& status) {
  switch (status.code()) {
    case StatusCode::kOk:
      return grpc::Status::OK;
    case StatusCode::kInvalidInput:
      return {grpc::StatusCode::INVALID_ARGUMENT, status.message()};
    case StatusCode::kNoSolution:
      return {grpc::StatusCode::FAILED_PRECONDITION, status.message()};
    case StatusCode::kInternal:
      return {grpc::StatusCode::INTERNAL, status.message()};
    case StatusCode::kConflict:
      return {grpc::StatusCode::ABORTED, status.message()};
    case StatusCode::kNotFound:
      return {grpc::StatusCode::NOT_FOUND, status.message()};
  }
  return {grpc::StatusCode::UNKNOWN, status.message()};
}

// A client's exit code for a failed call: the Status codes' (docs/interfaces.md §5, plus 4 for a
// conflict), 5 for a refused identity or role, 1 for anything else (the server unreachable).
inline int ExitCode(const grpc::Status& status) {
  switch (status.error_code()) {
    case grpc::StatusCode::OK:
      return 0;
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::NOT_FOUND:
      return 2;
    case grpc::StatusCode::FAILED_PRECONDITION:
      return 3;
    case grpc::StatusCode::ABORTED:
    case grpc::StatusCode::ALREADY_EXISTS:
      return 4;
    case grpc::StatusCode::PERMISSION_DENIED:
    case grpc::StatusCode::UNAUTHENTICATED:
      return 5;
    default:
      return 1;
  }
}

}  // namespace vgm
