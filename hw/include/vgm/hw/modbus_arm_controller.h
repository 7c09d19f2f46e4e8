// The Modbus TCP driver for any controller that implements docs/interfaces.md §7.
#pragma once

#include <memory>
#include <string>

#include "vgm/hw/arm_controller.h"

namespace vgm {

struct ModbusOptions {
  std::string host = "127.0.0.1";
  int port = 502;
  int unit_id = 1;
  int response_timeout_ms = 500;  // per request
  int retries = 2;                // further attempts of a failed request, each after a reconnect
  int reconnect_delay_ms = 100;   // between a failure and the reconnect
};

// Connects and checks the controller's joint count against num_joints; kInternal naming the
// address and libmodbus's reason when the controller cannot be reached.
StatusOr<std::unique_ptr<ArmController>> ConnectModbusArmController(const ModbusOptions& options,
                                                                    int num_joints);

}  // namespace vgm
