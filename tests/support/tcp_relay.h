// A TCP relay on loopback between a client and a server, whose cable can be pulled: Pull(ms)
// cuts every connection through it and refuses new ones for that long, as a lost link does;
// Hold(ms) forwards nothing for that long but keeps every connection, as a slow link does.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "vgm/common/status.h"

namespace vgm::testing {

class TcpRelay {
 public:
  explicit TcpRelay(int target_port) : target_port_(target_port) {
    listen_fd_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t length = sizeof(address);
    VGM_CHECK(listen_fd_ >= 0 &&
              bind(listen_fd_, reinterpret_cast<sockaddr*>(&address), length) == 0 &&
              listen(listen_fd_, 16) == 0 &&
              getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&address), &length) == 0);
    port_ = ntohs(address.sin_port);
    thread_ = std::thread([this] { Run(); });
  }
  ~TcpRelay() {
    stop_ = true;
    thread_.join();
    for (auto& [a, b] : pairs_) {
      close(a);
      close(b);
    }
    close(listen_fd_);
  }
  int port() const { return port_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  void Pull(int duration_ms) {
    down_until_ms_ = NowMs() + duration_ms;
    ++pulls_;
  }
  int pulls() const { return pulls_; }
  void Hold(int duration_ms) { held_until_ms_ = NowMs() + duration_ms; }

 private:
  static int64_t NowMs() {
    return std::chrono::duration_cast<std::chrono::milliseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }

  int Connect() const {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    address.sin_port = htons(static_cast<uint16_t>(target_port_));
    if (connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) != 0) {
      close(fd);
      return -1;
    }
    return fd;
  }

  void Run() {
    while (!stop_) {
      if (NowMs() < held_until_ms_) {  // what was sent waits in the sockets' buffers
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        continue;
      }
      const bool down = NowMs() < down_until_ms_;
      if (down) {  // the cable is out: every connection through it is gone
        for (auto& [a, b] : pairs_) {
          close(a);
          close(b);
        }
        pairs_.clear();
      }
      std::vector<pollfd> fds{{listen_fd_, POLLIN, 0}};
      for (const auto& [a, b] : pairs_) {
        fds.push_back({a, POLLIN, 0});
        fds.push_back({b, POLLIN, 0});
      }
      if (poll(fds.data(), fds.size(), 10) <= 0) continue;
      const size_t polled = pairs_.size();  // a pair accepted below has no entry in fds yet
      if (fds[0].revents & POLLIN) {
        const int client = accept(listen_fd_, nullptr, nullptr);
        const int server = client >= 0 && !down ? Connect() : -1;
        if (server >= 0) {
          pairs_.push_back({client, server});
        } else if (client >= 0) {
          close(client);
        }
      }
      std::vector<std::pair<int, int>> kept;
      for (size_t i = polled; i < pairs_.size(); ++i) kept.push_back(pairs_[i]);
      for (size_t i = 0; i < polled; ++i) {
        const auto [a, b] = pairs_[i];
        bool open = true;
        for (const auto& [from, to, revents] :
             {std::tuple{a, b, fds[1 + 2 * i].revents}, std::tuple{b, a, fds[2 + 2 * i].revents}}) {
          if (!open || !(revents & (POLLIN | POLLHUP | POLLERR))) continue;
          char buffer[65536];
          const ssize_t n = read(from, buffer, sizeof(buffer));
          open = n > 0 && send(to, buffer, static_cast<size_t>(n), MSG_NOSIGNAL) == n;
        }
        if (open) {
          kept.push_back({a, b});
        } else {
          close(a);
          close(b);
        }
      }
      pairs_ = std::move(kept);
    }
  }

  int target_port_;
  int listen_fd_ = -1;
  int port_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<int64_t> down_until_ms_{0};
  std::atomic<int64_t> held_until_ms_{0};
  std::atomic<int> pulls_{0};
  std::vector<std::pair<int, int>> pairs_;  // (client, server), the relay thread's only
  std::thread thread_;
};

}  // namespace vgm::testing
