#pragma once
// Signals a command takes itself instead of dying of them: blocked in this thread (so in every
// thread started after, which inherit the mask), readable as a descriptor for poll(), and taken
// one at a time. Make it before the command starts any thread. On destruction the ones still
// pending are taken first, so unblocking cannot kill the process after the fact.

#include <signal.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <initializer_list>

#include "armlab/core/errors.hpp"

namespace armlab::daemon {

class BlockedSignals {
 public:
  BlockedSignals(std::initializer_list<int> signals) {
    sigemptyset(&set_);
    for (const int s : signals) sigaddset(&set_, s);
    pthread_sigmask(SIG_BLOCK, &set_, &old_);
    fd_ = ::signalfd(-1, &set_, SFD_NONBLOCK | SFD_CLOEXEC);
    if (fd_ < 0) throw ArmlabError("signalfd failed: cannot take SIGTERM and Ctrl-C");
  }
  ~BlockedSignals() {
    while (take() != 0) {
    }
    ::close(fd_);
    pthread_sigmask(SIG_SETMASK, &old_, nullptr);
  }
  BlockedSignals(const BlockedSignals&) = delete;
  BlockedSignals& operator=(const BlockedSignals&) = delete;

  // Readable when one of the signals is pending.
  int fd() const { return fd_; }
  // The signal that arrived (the oldest pending), or 0 for none.
  int take() {
    signalfd_siginfo info{};
    return ::read(fd_, &info, sizeof info) == static_cast<ssize_t>(sizeof info)
               ? static_cast<int>(info.ssi_signo)
               : 0;
  }
  // Waits until one arrives; returns it.
  int wait() {
    int s = 0;
    sigwait(&set_, &s);
    return s;
  }

 private:
  sigset_t set_{};
  sigset_t old_{};
  int fd_ = -1;
};

}  // namespace armlab::daemon
