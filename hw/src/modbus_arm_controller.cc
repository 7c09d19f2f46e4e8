#include "vgm/hw/modbus_arm_controller.h"

#include <modbus/modbus.h>

#include <cerrno>
#include <chrono>
#include <functional>
#include <thread>
#include <vector>

#include "vgm/hw/register_map.h"

namespace vgm {
namespace {

namespace map = modbus_map;

class ModbusArmController final : public ArmController {
 public:
  ModbusArmController(ModbusOptions options, int num_joints)
      : options_(std::move(options)), num_joints_(num_joints) {}
  ~ModbusArmController() override { Disconnect(); }

  Status Connect() {
    Disconnect();
    const std::string port = std::to_string(options_.port);
    ctx_ = modbus_new_tcp_pi(options_.host.c_str(), port.c_str());
    if (ctx_ == nullptr) return Internal(Where() + ": cannot create a Modbus context");
    modbus_set_slave(ctx_, options_.unit_id);
    const auto timeout_us = static_cast<uint32_t>(options_.response_timeout_ms) * 1000u;
    modbus_set_response_timeout(ctx_, timeout_us / 1000000u, timeout_us % 1000000u);
    modbus_set_byte_timeout(ctx_, timeout_us / 1000000u, timeout_us % 1000000u);
    modbus_set_error_recovery(ctx_, MODBUS_ERROR_RECOVERY_NONE);  // retries are ours, bounded
    if (modbus_connect(ctx_) != 0) {
      const std::string reason = modbus_strerror(errno);
      Disconnect();
      return Internal(Where() + ": cannot connect: " + reason);
    }
    return Status::Ok();
  }

  Status CheckJointCount() {
    uint16_t count = 0;
    VGM_RETURN_IF_ERROR(WithRetries("read the joint count", [&] {
      return modbus_read_input_registers(ctx_, map::kNumJoints, 1, &count) == 1;
    }));
    if (count != num_joints_) {
      return InvalidInput(Where() + ": the controller has " + std::to_string(count) +
                          " joints, the arm model " + std::to_string(num_joints_));
    }
    return Status::Ok();
  }

  int NumJoints() const override { return num_joints_; }

  StatusOr<ControllerStatus> ReadStatus() override {
    uint16_t head[4] = {};
    std::vector<uint16_t> joints(2 * size_t(num_joints_));
    // Two reads, not one spanning the unmapped registers 4-9: a strict controller may refuse those.
    VGM_RETURN_IF_ERROR(WithRetries("read the status", [&] {
      return modbus_read_input_registers(ctx_, map::kState, 4, head) == 4 &&
             modbus_read_input_registers(ctx_, map::kMeasuredBase, 2 * num_joints_,
                                         joints.data()) == 2 * num_joints_;
    }));
    if (head[map::kState] > 3 || head[map::kFault] > 4) {
      return Internal(Where() + ": the controller reports state " +
                      std::to_string(head[map::kState]) + ", fault " +
                      std::to_string(head[map::kFault]) +
                      " (not a fault code of docs/interfaces.md §7)");
    }
    ControllerStatus status;
    status.state = static_cast<ControllerState>(head[map::kState]);
    status.sequence = head[map::kAcceptedSequence];
    status.fault = static_cast<ControllerFault>(head[map::kFault]);
    status.q_measured.resize(num_joints_);
    for (int i = 0; i < num_joints_; ++i) status.q_measured[i] = map::DecodeRad(&joints[2 * i]);
    return status;
  }

  Status Move(const Eigen::VectorXd& q_target, uint16_t sequence) override {
    VGM_CHECK(q_target.size() == num_joints_);
    std::vector<uint16_t> targets(2 * size_t(num_joints_));
    for (int i = 0; i < num_joints_; ++i) {
      const auto micro = map::ToMicroRad(q_target[i]);
      if (!micro)
        return InvalidInput("joint " + std::to_string(i) + " target does not fit 32 bits");
      map::EncodeMicroRad(*micro, &targets[2 * i]);
    }
    // Targets first, then the command: the controller acts on the command write.
    VGM_RETURN_IF_ERROR(WithRetries("write the targets", [&] {
      return modbus_write_registers(ctx_, map::kTargetBase, 2 * num_joints_, targets.data()) ==
             2 * num_joints_;
    }));
    return WriteCommand(ControllerCommand::kMove, sequence);
  }

  Status Stop(uint16_t sequence) override {
    return WriteCommand(ControllerCommand::kStop, sequence);
  }
  Status ClearFault(uint16_t sequence) override {
    return WriteCommand(ControllerCommand::kClearFault, sequence);
  }

 private:
  std::string Where() const {
    return "Modbus controller " + options_.host + ":" + std::to_string(options_.port);
  }

  Status WriteCommand(ControllerCommand command, uint16_t sequence) {
    const uint16_t registers[2] = {static_cast<uint16_t>(command), sequence};
    return WithRetries("write the command", [&] {
      return modbus_write_registers(ctx_, map::kCommand, 2, registers) == 2;
    });
  }

  // One attempt, then up to options_.retries more, each after a reconnect: bounded, never a loop
  // without end.
  Status WithRetries(const std::string& what, const std::function<bool()>& request) {
    std::string reason;
    int attempts = 0;
    for (int attempt = 0; attempt <= options_.retries; ++attempt) {
      ++attempts;
      if (ctx_ == nullptr || attempt > 0) {
        std::this_thread::sleep_for(
            std::chrono::milliseconds(attempt > 0 ? options_.reconnect_delay_ms : 0));
        const Status connected = Connect();
        if (!connected.ok()) {
          reason = connected.message();
          continue;
        }
      }
      if (request()) return Status::Ok();
      reason = modbus_strerror(errno);
      // A Modbus exception is the controller's answer, not a link failure: do not retry it.
      if (errno > MODBUS_ENOBASE && errno < MODBUS_ENOBASE + 20) break;
    }
    Disconnect();
    return Internal(Where() + ": cannot " + what + " after " + std::to_string(attempts) +
                    (attempts == 1 ? " attempt: " : " attempts: ") + reason);
  }

  void Disconnect() {
    if (ctx_ == nullptr) return;
    modbus_close(ctx_);
    modbus_free(ctx_);
    ctx_ = nullptr;
  }

  ModbusOptions options_;
  int num_joints_;
  modbus_t* ctx_ = nullptr;
};

}  // namespace

StatusOr<std::unique_ptr<ArmController>> ConnectModbusArmController(const ModbusOptions& options,
                                                                    int num_joints) {
  if (num_joints < 1 || num_joints > map::kMaxJoints) {
    return InvalidInput("joint count " + std::to_string(num_joints) + " outside 1.." +
                        std::to_string(map::kMaxJoints));
  }
  if (options.response_timeout_ms < 1 || options.retries < 0 || options.reconnect_delay_ms < 0) {
    return InvalidInput(
        "modbus: response_timeout_ms must be >= 1, retries and reconnect_delay_ms >= 0");
  }
  auto controller = std::make_unique<ModbusArmController>(options, num_joints);
  VGM_RETURN_IF_ERROR(controller->Connect());
  VGM_RETURN_IF_ERROR(controller->CheckJointCount());
  return std::unique_ptr<ArmController>(std::move(controller));
}

}  // namespace vgm
