// What a daemon's grpc.health.v1 says: SERVING while its database takes writes, NOT_SERVING when
// a probe write fails (a full disk, a read-only or vanished file), probed on a thread of its own.
#pragma once

#include <grpcpp/health_check_service_interface.h>

#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

#include "vgm/common/status.h"

namespace vgm {

inline constexpr int kHealthProbeMs = 2000;  // how often the daemons probe their database

class HealthReporter {
 public:
  // probe: a small committed write (RoverStore / GroundStore::ProbeWritable); `who` names the
  // daemon in its log lines. The first probe runs before the constructor returns.
  HealthReporter(grpc::HealthCheckServiceInterface* health, std::function<Status()> probe,
                 int period_ms, std::string who);
  ~HealthReporter();
  bool serving() const { return serving_; }

 private:
  void ProbeOnce();

  grpc::HealthCheckServiceInterface* health_;
  std::function<Status()> probe_;
  const int period_ms_;
  const std::string who_;
  std::atomic<bool> serving_{false};
  bool first_ = true;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace vgm
