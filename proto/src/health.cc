#include "vgm/rpc/health.h"

#include <iostream>

namespace vgm {

HealthReporter::HealthReporter(grpc::HealthCheckServiceInterface* health,
                               std::function<Status()> probe, int period_ms, std::string who)
    : health_(health), probe_(std::move(probe)), period_ms_(period_ms), who_(std::move(who)) {
  VGM_CHECK(health_ != nullptr && period_ms_ > 0);
  ProbeOnce();
  thread_ = std::thread([this] {
    std::unique_lock lock(mutex_);
    while (!wake_.wait_for(lock, std::chrono::milliseconds(period_ms_), [this] { return stop_; })) {
      lock.unlock();
      ProbeOnce();
      lock.lock();
    }
  });
}

HealthReporter::~HealthReporter() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void HealthReporter::ProbeOnce() {
  const Status probed = probe_();
  const bool serving = probed.ok();
  if (first_ || serving != serving_) {
    std::cerr << who_ << ": health: "
              << (serving ? std::string("SERVING") : "NOT_SERVING: " + probed.message())
              << std::endl;
  }
  first_ = false;
  serving_ = serving;
  health_->SetServingStatus(serving);  // "" and every named service alike
}

}  // namespace vgm
