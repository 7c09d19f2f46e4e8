#include "vgm/server/ground.h"

#include <chrono>
#include <iostream>

namespace vgm {

Ground::Ground(RoverLink* link, RoverWatch* watch, DownlinkIntake* intake, Observer* observer,
               ModelBank* bank, Planner* planner, int poll_ms)
    : link_(link),
      watch_(watch),
      intake_(intake),
      observer_(observer),
      bank_(bank),
      planner_(planner),
      poll_ms_(poll_ms) {}

Ground::~Ground() { Shutdown(); }

Status Ground::Start() {
  VGM_RETURN_IF_ERROR(bank_->Load());
  VGM_RETURN_IF_ERROR(bank_->RefitIfNeeded().status());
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
    if (loop_wake_.wait_for(lock, std::chrono::milliseconds(poll_ms_), [this] { return stop_; })) {
      return;
    }
  }
}

StatusOr<SyncReport> Ground::Sync() {
  std::lock_guard lock(sync_mutex_);
  SyncReport report;
  watch_->Refresh(*link_);
  if (watch_->view().reachable) {
    DownlinkIntake::Pulled pulled;
    const Status status = intake_->Pull(&pulled);
    report.records = pulled.records;
    report.images = pulled.images;
    if (!status.ok()) watch_->NoteError(status.message());
  }
  VGM_ASSIGN_OR_RETURN(report.poses_observed, observer_->ObserveNew());
  VGM_ASSIGN_OR_RETURN(report.refit, bank_->RefitIfNeeded());
  if (watch_->view().reachable) VGM_RETURN_IF_ERROR(planner_->UplinkPending());
  return report;
}

}  // namespace vgm
