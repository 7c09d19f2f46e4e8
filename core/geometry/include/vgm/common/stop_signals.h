// How vgm's long-running processes wait for SIGTERM / SIGINT: the signals are blocked when this
// is made (first thing in main, before any thread exists, so every thread inherits the mask and
// none is interrupted), and Wait() sleeps in sigwait until one arrives: no timer, no CPU.
#pragma once

#include <pthread.h>

#include <csignal>

namespace vgm {

class StopSignals {
 public:
  StopSignals() {
    sigemptyset(&set_);
    sigaddset(&set_, SIGTERM);
    sigaddset(&set_, SIGINT);
    pthread_sigmask(SIG_BLOCK, &set_, nullptr);
  }
  // The signal that arrived.
  int Wait() {
    int received = 0;
    sigwait(&set_, &received);
    return received;
  }

 private:
  sigset_t set_;
};

}  // namespace vgm
