// The ground's sync cycle, every poll_ms in the background and on request: ask the rover for
// its status, pull the downlink (DownlinkIntake), detect and sample what came down (Observer),
// refit when a calibration sweep is in (ModelBank), and uplink what is signed but not yet
// acknowledged (Planner). The parts are made and wired in main.cc.
#pragma once

#include <condition_variable>
#include <mutex>
#include <thread>

#include "vgm/server/downlink_intake.h"
#include "vgm/server/model_bank.h"
#include "vgm/server/observer.h"
#include "vgm/server/planner.h"
#include "vgm/server/rover_link.h"

namespace vgm {

struct SyncReport {
  int records = 0;
  int images = 0;
  int poses_observed = 0;
  bool refit = false;
};

class Ground {
 public:
  Ground(RoverLink* link, RoverWatch* watch, DownlinkIntake* intake, Observer* observer,
         ModelBank* bank, Planner* planner, int poll_ms);
  ~Ground();

  // Loads (or fits) the models, then syncs every poll_ms in the background.
  Status Start();
  void Shutdown();
  // One cycle now.
  StatusOr<SyncReport> Sync();

 private:
  void Loop();

  RoverLink* link_;
  RoverWatch* watch_;
  DownlinkIntake* intake_;
  Observer* observer_;
  ModelBank* bank_;
  Planner* planner_;
  const int poll_ms_;

  std::mutex sync_mutex_;  // one cycle at a time
  std::mutex loop_mutex_;
  std::condition_variable loop_wake_;
  bool stop_ = false;
  std::thread loop_;
};

}  // namespace vgm
