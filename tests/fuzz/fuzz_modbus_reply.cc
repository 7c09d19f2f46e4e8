// The rover's Modbus reply path: the real driver (libmodbus underneath) against a controller that
// answers with the fuzzer's bytes. A loopback listener in this process accepts the driver's
// connections and answers each request with the input's next reply; the driver must turn every
// reply, however malformed (short, long, wrong function, exception, wrong unit or transaction,
// impossible state or fault codes), into a status or a checked value, never a crash or a hang.
//
// Input: byte 0 picks the call after the connect (joint count only, status, move, stop, clear
// fault), bit 3 whether each reply's transaction id is copied from its request (so the fuzzer
// reaches the PDU without guessing it), bit 4 one retry after a reconnect; byte 1 the joint
// count (1..16); then replies, each one length byte and that many bytes. Out of replies, the
// listener closes the link.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "fuzz_input.h"
#include "vgm/hw/modbus_arm_controller.h"

namespace {

struct Listener {
  int fd = -1;
  int port = 0;
  Listener() {
    fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t length = sizeof(address);
    const int one = 1;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
    if (fd < 0 || bind(fd, reinterpret_cast<sockaddr*>(&address), length) != 0 ||
        listen(fd, 4) != 0 ||
        getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) != 0) {
      std::perror("fuzz_modbus_reply: loopback listener");
      std::abort();
    }
    port = ntohs(address.sin_port);
  }
};

bool ReadAll(int fd, uint8_t* out, size_t n) {
  for (size_t got = 0; got < n;) {
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, 200) <= 0) return false;
    const ssize_t r = read(fd, out + got, n - got);
    if (r <= 0) return false;
    got += static_cast<size_t>(r);
  }
  return true;
}

// Serves connections until `done`: each request (MBAP header, then its PDU) gets the next reply.
void Serve(int listen_fd, const std::vector<std::string>& replies, bool copy_transaction,
           const std::atomic<bool>& done) {
  size_t next = 0;
  while (!done.load()) {
    pollfd p{listen_fd, POLLIN, 0};
    if (poll(&p, 1, 1) <= 0) continue;
    const int fd = accept(listen_fd, nullptr, nullptr);
    if (fd < 0) continue;
    while (next < replies.size()) {
      uint8_t header[7];
      if (!ReadAll(fd, header, sizeof(header))) break;
      const size_t length = (size_t{header[4]} << 8) | header[5];
      std::vector<uint8_t> pdu(length > 0 ? length - 1 : 0);
      if (length > 260 || !ReadAll(fd, pdu.data(), pdu.size())) break;
      std::string reply = replies[next++];
      if (copy_transaction && reply.size() >= 2) {
        reply[0] = static_cast<char>(header[0]);
        reply[1] = static_cast<char>(header[1]);
      }
      // MSG_NOSIGNAL: the driver may have hung up already (SIGPIPE would end the fuzzer).
      if (send(fd, reply.data(), reply.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(reply.size()))
        break;
    }
    close(fd);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const Listener listener;
  if (size < 2) return 0;
  const int call = data[0] & 7;
  const bool copy_transaction = (data[0] & 8) != 0;
  const int joints = 1 + data[1] % 16;
  std::vector<std::string> replies;
  for (size_t at = 2; at < size;) {
    const size_t n = data[at++];
    const size_t take = std::min(n, size - at);
    replies.push_back(vgm::fuzz::Text(data + at, take));
    at += take;
  }
  std::atomic<bool> done{false};
  std::thread server(Serve, listener.fd, std::cref(replies), copy_transaction, std::cref(done));
  vgm::ModbusOptions options;
  options.port = listener.port;
  options.response_timeout_ms = 1;       // loopback answers at once; a short reply costs this
  options.retries = (data[0] >> 4) & 1;  // the reconnect path too
  options.reconnect_delay_ms = 0;
  auto controller = vgm::ConnectModbusArmController(options, joints);
  vgm::Status result = controller.status();
  if (controller.ok()) {
    vgm::ArmController& arm = **controller;
    switch (call) {
      case 1: {
        const auto status = arm.ReadStatus();
        if (status.ok() && status->q_measured.size() != joints) std::abort();
        result = status.status();
        break;
      }
      case 2:
        result = arm.Move(Eigen::VectorXd::Constant(joints, 0.25), 7);
        break;
      case 3:
        result = arm.Stop(8);
        break;
      case 4:
        result = arm.ClearFault(9);
        break;
      default:
        break;
    }
  }
  // Triage: what the driver made of each input (VGM_FUZZ_VERBOSE=1 with the replay).
  static const bool verbose = std::getenv("VGM_FUZZ_VERBOSE") != nullptr;
  if (verbose)
    std::fprintf(stderr, "call %d: %s\n", call, result.ok() ? "ok" : result.message().c_str());
  controller = vgm::Internal("done");  // hang up first: the listener waits for a request
  done = true;
  server.join();
  return 0;
}
