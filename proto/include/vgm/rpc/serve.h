// Starting a daemon's gRPC server, one way for every daemon.
#pragma once

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>

#include "vgm/common/status.h"

namespace vgm {

struct Serving {
  std::unique_ptr<grpc::Server> server;
  std::string address;  // host:port actually bound (port 0 in `listen` picks a free one)
};

// Serves `service` on `listen` ("host:port") with `credentials` (MakeServerCredentials in
// vgm/rpc/tls.h); kInternal naming the address when it cannot bind.
inline StatusOr<Serving> Serve(const std::string& listen, grpc::Service* service,
                               std::shared_ptr<grpc::ServerCredentials> credentials) {
  // grpc.health.v1 on every daemon (HealthReporter in vgm/rpc/health.h sets what it says).
  grpc::EnableDefaultHealthCheckService(true);
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(listen, std::move(credentials), &port);
  builder.RegisterService(service);
  Serving serving{builder.BuildAndStart(), ""};
  if (serving.server == nullptr || port == 0) {
    return Internal("cannot listen for gRPC on " + listen);
  }
  serving.address = listen.substr(0, listen.rfind(':')) + ":" + std::to_string(port);
  return serving;
}

}  // namespace vgm
