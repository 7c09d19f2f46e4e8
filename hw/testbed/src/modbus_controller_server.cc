#include "vgm/testbed/modbus_controller_server.h"

#include <arpa/inet.h>
#include <modbus/modbus.h>
#include <netinet/in.h>
#include <sys/select.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <mutex>
#include <set>
#include <thread>

#include "vgm/hw/register_map.h"

namespace vgm {
namespace {

namespace map = modbus_map;
using Clock = std::chrono::steady_clock;

bool IsWrite(uint8_t function) {
  return function == 0x05 || function == 0x06 || function == 0x0F || function == 0x10 ||
         function == 0x16 || function == 0x17;
}
// Whether a write request (function 6, 16, 22 or 23) touches holding register 0, the command.
bool WritesCommand(const uint8_t* pdu) {
  const int address = (pdu[1] << 8) | pdu[2];
  switch (pdu[0]) {
    case 0x06:
    case 0x16:
      return address == map::kCommand;
    case 0x10:
      return address <= map::kCommand;
    case 0x17: {
      const int write_address = (pdu[5] << 8) | pdu[6];
      return write_address <= map::kCommand;
    }
    default:
      return false;
  }
}

class Server final : public ModbusControllerServer {
 public:
  Server(std::shared_ptr<JointSimulator> sim, ControllerServerOptions options)
      : sim_(std::move(sim)), options_(std::move(options)) {}

  ~Server() override {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    for (int fd : clients_) close(fd);
    if (listen_fd_ >= 0) close(listen_fd_);
    if (mapping_ != nullptr) modbus_mapping_free(mapping_);
    if (ctx_ != nullptr) modbus_free(ctx_);
  }

  Status Listen() {
    const int n = sim_->NumJoints();
    if (n > map::kMaxJoints) return InvalidInput("more than 16 joints");
    ctx_ = modbus_new_tcp(options_.host.c_str(), options_.port);
    if (ctx_ == nullptr) return Internal("cannot create a Modbus server context");
    mapping_ = modbus_mapping_new(0, 0, map::kTargetBase + 2 * n, map::kMeasuredBase + 2 * n);
    if (mapping_ == nullptr) return Internal("cannot allocate the Modbus register map");
    listen_fd_ = modbus_tcp_listen(ctx_, 4);
    if (listen_fd_ < 0) {
      return Internal("cannot listen on " + options_.host + ":" + std::to_string(options_.port) +
                      ": " + modbus_strerror(errno));
    }
    sockaddr_in address{};
    socklen_t length = sizeof(address);
    getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&address), &length);
    port_ = ntohs(address.sin_port);
    mapping_->tab_input_registers[map::kNumJoints] = static_cast<uint16_t>(n);
    last_request_ = Clock::now();
    thread_ = std::thread([this] { Loop(); });
    return Status::Ok();
  }

  int port() const override { return port_; }

  ControllerServerCounters counters() const override {
    std::lock_guard lock(counters_mutex_);
    return counters_;
  }

  void DropLink(int duration_ms) override { drop_until_ms_ = NowMs() + duration_ms; }

 private:
  static int64_t NowMs() {
    return std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now().time_since_epoch())
        .count();
  }

  void PublishInputs() {
    const ControllerStatus status = sim_->Status();
    uint16_t* in = mapping_->tab_input_registers;
    in[map::kState] = static_cast<uint16_t>(status.state);
    in[map::kAcceptedSequence] = status.sequence;
    in[map::kFault] = static_cast<uint16_t>(status.fault);
    for (int i = 0; i < status.q_measured.size(); ++i) {
      // Encoder readings are within the joint limits, far inside 32 bits.
      map::EncodeMicroRad(*map::ToMicroRad(status.q_measured[i]), &in[map::kMeasuredBase + 2 * i]);
    }
  }

  void ApplyCommand() {
    const uint16_t* hold = mapping_->tab_registers;
    Eigen::VectorXd q_target(sim_->NumJoints());
    for (int i = 0; i < q_target.size(); ++i) {
      q_target[i] = map::DecodeRad(&hold[map::kTargetBase + 2 * i]);
    }
    const uint16_t command = hold[map::kCommand];
    // Unknown command values reach the simulator, which faults with 3 (bad command).
    sim_->Command(static_cast<ControllerCommand>(command), hold[map::kCommandSequence], q_target);
  }

  void CloseClient(int fd) {
    close(fd);
    clients_.erase(fd);
  }

  void Loop() {
    uint8_t query[MODBUS_TCP_MAX_ADU_LENGTH];
    const int header = modbus_get_header_length(ctx_);
    while (!stop_) {
      const bool dropped = NowMs() < drop_until_ms_;
      if (dropped && !clients_.empty()) {
        for (int fd : std::set<int>(clients_)) CloseClient(fd);
      }
      if (options_.watchdog_ms > 0 &&
          Clock::now() - last_request_ > std::chrono::milliseconds(options_.watchdog_ms) &&
          sim_->Status().state == ControllerState::kMoving) {
        sim_->Estop();
      }
      fd_set readable;
      FD_ZERO(&readable);
      FD_SET(listen_fd_, &readable);
      int max_fd = listen_fd_;
      for (int fd : clients_) {
        FD_SET(fd, &readable);
        max_fd = std::max(max_fd, fd);
      }
      timeval timeout{0, 5000};
      if (select(max_fd + 1, &readable, nullptr, nullptr, &timeout) <= 0) continue;
      if (FD_ISSET(listen_fd_, &readable)) {
        int server_fd = listen_fd_;
        const int fd = modbus_tcp_accept(ctx_, &server_fd);
        if (fd >= 0) {
          if (dropped) {
            close(fd);
          } else {
            clients_.insert(fd);
            std::lock_guard lock(counters_mutex_);
            ++counters_.connections;
          }
        }
      }
      for (int fd : std::set<int>(clients_)) {
        if (!FD_ISSET(fd, &readable)) continue;
        modbus_set_socket(ctx_, fd);
        const int length = modbus_receive(ctx_, query);
        if (length == 0) continue;  // addressed to another unit
        if (length < 0) {
          CloseClient(fd);
          continue;
        }
        last_request_ = Clock::now();
        const uint8_t* pdu = query + header;
        {
          std::lock_guard lock(counters_mutex_);
          ++counters_.requests;
          if (IsWrite(pdu[0])) ++counters_.writes;
        }
        PublishInputs();
        if (modbus_reply(ctx_, query, length, mapping_) < 0) {
          CloseClient(fd);
          continue;
        }
        if (WritesCommand(pdu)) ApplyCommand();
      }
    }
  }

  std::shared_ptr<JointSimulator> sim_;
  ControllerServerOptions options_;
  modbus_t* ctx_ = nullptr;
  modbus_mapping_t* mapping_ = nullptr;
  int listen_fd_ = -1;
  int port_ = 0;
  std::set<int> clients_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<int64_t> drop_until_ms_{0};
  Clock::time_point last_request_;
  mutable std::mutex counters_mutex_;
  ControllerServerCounters counters_;
};

}  // namespace

StatusOr<std::unique_ptr<ModbusControllerServer>> ModbusControllerServer::Start(
    std::shared_ptr<JointSimulator> sim, const ControllerServerOptions& options) {
  auto server = std::make_unique<Server>(std::move(sim), options);
  VGM_RETURN_IF_ERROR(server->Listen());
  return std::unique_ptr<ModbusControllerServer>(std::move(server));
}

}  // namespace vgm
