#pragma once
// `armlabd run` in the background for the end-to-end tests (the simulated cell, the realtime
// control loop, servos behind a pty), its output in a file, and raw clients of its socket.

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "support/command.hpp"
#include "support/property.hpp"
#include "support/sanitized.hpp"
#include "support/temp_dir.hpp"

namespace armlab::testing {

namespace fs = std::filesystem;

// Under a sanitizer the control loop runs at 100 Hz: the instrumented daemon holds about 100 Hz,
// and overrunning a 200 Hz loop it sends goals late enough to drive the shoulder past its velocity
// limit, or misses the emulator's replies (docs/sanitizers.md).
inline void pace_for_sanitizer(const fs::path& config) {
  if (!kSanitized) return;
  std::ifstream in(config / "armlabd.yaml");
  std::string yaml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t rate = yaml.find("rate: 200 Hz");
  if (rate != std::string::npos) yaml.replace(rate, 12, "rate: 100 Hz");
  std::ofstream(config / "armlabd.yaml") << yaml;
}

// A copy of the shipped config in `dir`/config, paced as above, for a test to edit.
inline fs::path copied_config(const fs::path& dir) {
  fs::path config = dir / "config";
  fs::copy(source_path("config"), config, fs::copy_options::recursive);
  pace_for_sanitizer(config);
  return config;
}

// The servos of the simulated cell are a thread of this machine: in a long test on a loaded
// 2-core machine (a browser rendering without a GPU beside it) that thread can miss five replies
// in a row, which a real servo does not. Edits `config`/armlabd.yaml to allow 20 (100 ms).
inline void allow_20_missed_replies(const fs::path& config) {
  std::ifstream in(config / "armlabd.yaml");
  std::string yaml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t failures = yaml.find("max_consecutive_bus_failures: 5");
  if (failures == std::string::npos)
    throw std::runtime_error("config/armlabd.yaml no longer says max_consecutive_bus_failures: 5");
  yaml.replace(failures, 31, "max_consecutive_bus_failures: 20");
  std::ofstream(config / "armlabd.yaml") << yaml;
}

// The shipped config (200 Hz), or under a sanitizer a paced copy in `dir`; then `extra`: armlabd
// run's arguments for the Daemon below.
inline std::vector<std::string> paced_config(const fs::path& dir,
                                             std::vector<std::string> extra = {}) {
  if (!kSanitized) return extra;
  extra.insert(extra.begin(), {"--config", copied_config(dir).string()});
  return extra;
}

// A client of the control socket speaking the protocol by hand (what armlabctl hides).
class SocketClient {
 public:
  explicit SocketClient(const fs::path& socket, bool nonblocking = false) {
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | (nonblocking ? SOCK_NONBLOCK : 0), 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, socket.c_str(), sizeof a.sun_path - 1);
    connect_errno_ =
        ::connect(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0 ? 0 : errno;
    const timeval send_timeout{0, 500000};  // a flood stops when the daemon stops taking it
    ::setsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &send_timeout, sizeof send_timeout);
  }
  ~SocketClient() {
    if (fd_ >= 0) ::close(fd_);
  }
  SocketClient(const SocketClient&) = delete;
  SocketClient& operator=(const SocketClient&) = delete;
  SocketClient(SocketClient&& o) noexcept
      : fd_(o.fd_), connect_errno_(o.connect_errno_), in_(std::move(o.in_)) {
    o.fd_ = -1;
  }

  bool connected() const { return connect_errno_ == 0; }
  int connect_errno() const { return connect_errno_; }
  int fd() const { return fd_; }

  bool send(const std::string& bytes) const {
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
      if (n <= 0) return false;
      done += static_cast<std::size_t>(n);
    }
    return true;
  }
  // The next reply line, or nothing after `seconds` or when the daemon hung up.
  std::optional<std::string> line(double seconds = 5.0) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    for (;;) {
      if (const auto eol = in_.find('\n'); eol != std::string::npos) {
        std::string l = in_.substr(0, eol);
        in_.erase(0, eol + 1);
        return l;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          until - std::chrono::steady_clock::now());
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(std::max<std::int64_t>(left.count(), 0))) <= 0)
        return std::nullopt;
      char buf[4096];
      const ssize_t n = ::recv(fd_, buf, sizeof buf, MSG_DONTWAIT);
      if (n == 0) return std::nullopt;
      if (n > 0) in_.append(buf, static_cast<std::size_t>(n));
      if (left.count() <= 0 && in_.find('\n') == std::string::npos) return std::nullopt;
    }
  }
  // A refusal may already be waiting even when the daemon hung up before the request went.
  std::optional<std::string> ask(const std::string& request, double seconds = 5.0) {
    const bool sent = send(request + "\n");
    return sent ? line(seconds) : line(0);
  }

 private:
  int fd_ = -1;
  int connect_errno_ = 0;
  std::string in_;
};

#if defined(ARMLABD_PATH) && defined(ARMLABCTL_PATH)
// armlabd run in the background; stopped with SIGTERM (or SIGKILL by the destructor).
class Daemon {
 public:
  // `nofile`: the open-file limit the daemon runs with (0: inherited).
  explicit Daemon(const fs::path& dir, std::vector<std::string> extra_args = {}, rlim_t nofile = 0)
      : socket_(dir / "armlabd.sock"), log_(dir / "armlabd.log") {
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    posix_spawn_file_actions_addchdir_np(&actions, dir.c_str());  // relative outputs land in `dir`
    std::vector<std::string> args = {ARMLABD_PATH, "run", "--socket", socket_.string(),
                                     "--no-realtime"};
    // No page unless the test asks for one: tests run side by side, and 8080 is one port.
    if (std::find(extra_args.begin(), extra_args.end(), "--web") == extra_args.end())
      args.insert(args.end(), {"--web", "off"});
    args.insert(args.end(), extra_args.begin(), extra_args.end());
    std::vector<char*> argv;
    argv.reserve(args.size() + 1);
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    rlimit old{};
    if (nofile != 0) {  // the child inherits it; the test's own limit comes back right after
      ::getrlimit(RLIMIT_NOFILE, &old);
      const rlimit low{nofile, old.rlim_max};
      ::setrlimit(RLIMIT_NOFILE, &low);
    }
    if (posix_spawn(&pid_, ARMLABD_PATH, &actions, nullptr, argv.data(), environ) != 0) pid_ = -1;
    if (nofile != 0) ::setrlimit(RLIMIT_NOFILE, &old);
    posix_spawn_file_actions_destroy(&actions);
  }
  ~Daemon() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  CommandRun ctl(const std::string& args) const {
    // `timeout`: a daemon that never answers fails the test instead of holding it.
    return run_command("timeout -s KILL 30 " + std::string(ARMLABCTL_PATH) + " --socket " +
                       socket_.string() + " " + args);
  }
  // Waits until armlabctl status answers (the daemon has started), at most `seconds`.
  bool wait_ready(double seconds) const {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < until) {
      if (!running()) return false;
      if (ctl("status").exit_code == 0) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return false;
  }
  // Polls status until its output contains `text`, at most `seconds`.
  bool wait_status(const std::string& text, double seconds) const {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < until) {
      if (ctl("status").output.find(text) != std::string::npos) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return false;
  }
  // Still alive (not exited, not killed by a signal).
  bool running() const {
    if (pid_ <= 0) return false;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == 0) return true;
    exit_status_ = status;
    pid_ = -1;
    return false;
  }
  void signal(int s) const { ::kill(pid_, s); }
  // SIGTERM, then its exit code (-1 if it did not exit normally).
  int terminate() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      ::waitpid(pid_, &exit_status_, 0);
      pid_ = -1;
    }
    return WIFEXITED(exit_status_) ? WEXITSTATUS(exit_status_) : -1;
  }
  // User plus system CPU seconds the daemon has used so far (from /proc).
  double cpu_seconds() const {
    std::ifstream in("/proc/" + std::to_string(pid_) + "/stat");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::istringstream fields(text.substr(text.rfind(')') + 2));
    std::string f;
    double ticks = 0;
    for (int i = 3; i <= 15 && fields >> f; ++i) {
      if (i == 14 || i == 15) ticks += std::stod(f);
    }
    return ticks / static_cast<double>(::sysconf(_SC_CLK_TCK));
  }
  std::string log() const {
    std::ifstream in(log_);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  const fs::path& socket() const { return socket_; }
  pid_t pid() const { return pid_; }

 private:
  fs::path socket_;
  fs::path log_;
  mutable pid_t pid_ = -1;
  mutable int exit_status_ = -1;
};
#endif

}  // namespace armlab::testing
