// A Modbus TCP server that implements docs/interfaces.md §7 in front of a JointSimulator: the
// simulated twin of the rover's joint controllers, reachable by any standard Modbus TCP client.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "vgm/common/status.h"
#include "vgm/testbed/joint_simulator.h"

namespace vgm {

struct ControllerServerOptions {
  std::string host = "127.0.0.1";
  int port = 0;  // 0: an ephemeral port, see port()
  // A moving arm whose clients have all been silent this long is halted with fault 4 (estop),
  // as a real controller's comms watchdog does; 0 disables the watchdog.
  int watchdog_ms = 1000;
};

struct ControllerServerCounters {
  uint64_t requests = 0;
  uint64_t writes = 0;  // write requests of any kind (function codes 5, 6, 15, 16, 22, 23)
  uint64_t connections = 0;
};

class ModbusControllerServer {
 public:
  static StatusOr<std::unique_ptr<ModbusControllerServer>> Start(
      std::shared_ptr<JointSimulator> sim, const ControllerServerOptions& options);
  virtual ~ModbusControllerServer() = default;

  virtual int port() const = 0;
  virtual ControllerServerCounters counters() const = 0;
  // Closes every connection and refuses new ones for duration_ms: a cable pulled and put back.
  virtual void DropLink(int duration_ms) = 0;
};

}  // namespace vgm
