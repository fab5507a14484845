#include "armlab/servo_emulator/pty_server.hpp"

#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <pty.h>
#include <sched.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>

#include "armlab/core/errors.hpp"
#include "tty_speed.hpp"

namespace armlab::sim {
namespace {

class Fd {
 public:
  Fd() = default;
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() { reset(); }
  Fd(Fd&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }
  Fd& operator=(Fd&& other) noexcept {
    if (this != &other) {
      reset();
      fd_ = other.fd_;
      other.fd_ = -1;
    }
    return *this;
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }
  explicit operator bool() const { return fd_ >= 0; }
  void reset() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

 private:
  int fd_ = -1;
};

std::string errno_text() {
  return std::strerror(errno);
}

}  // namespace

struct PtyServer::Impl {
  std::unique_ptr<ServoBus> bus;
  const Clock& clock;
  PtyServerOptions options;
  mutable std::mutex mutex;
  Fd master;
  Fd slave;  // held open so a client closing its end is not a hang-up
  std::string device;
  PtyStats stats;
  bool unplug_done = false;
  bool replug_done = false;
  std::jthread thread;

  Impl(std::unique_ptr<ServoBus> b, const Clock& c, PtyServerOptions o)
      : bus(std::move(b)), clock(c), options(std::move(o)) {}

  void open_locked() {
    int m = -1;
    int s = -1;
    std::array<char, 128> name{};
    if (::openpty(&m, &s, name.data(), nullptr, nullptr) != 0) {
      throw ArmlabError("servo emulator: openpty failed (" + errno_text() +
                        "); is /dev/ptmx available and devpts mounted?");
    }
    master = Fd(m);
    slave = Fd(s);
    ::fcntl(m, F_SETFD, FD_CLOEXEC);
    ::fcntl(s, F_SETFD, FD_CLOEXEC);
    ::fcntl(m, F_SETFL, ::fcntl(m, F_GETFL) | O_NONBLOCK);
    termios raw{};
    if (::tcgetattr(s, &raw) == 0) {
      ::cfmakeraw(&raw);
      ::tcsetattr(s, TCSANOW, &raw);
    }
    device = name.data();
    if (!options.link_path.empty()) {
      const std::string tmp = options.link_path + ".new";
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      std::filesystem::create_symlink(device, tmp, ec);
      if (!ec) std::filesystem::rename(tmp, options.link_path, ec);
      if (ec) {
        throw ArmlabError("servo emulator: cannot point " + options.link_path + " at " + device +
                          " (" + ec.message() + "); choose a link path in a writable directory");
      }
    }
  }

  void close_locked() {
    master.reset();
    slave.reset();
    device.clear();
    bus->disconnect();
    if (!options.link_path.empty()) {
      std::error_code ec;
      std::filesystem::remove(options.link_path, ec);
    }
  }

  void run(const std::stop_token& stop) {
    const double step_s = to_seconds(options.step);
    TimePoint last = clock.now();
    std::array<std::uint8_t, 4096> in{};
    std::array<std::uint8_t, 8192> out{};
    while (!stop.stop_requested()) {
      Duration wait = options.step;
      int fd = -1;
      {
        std::lock_guard lock(mutex);
        const TimePoint now = clock.now();
        // One wake-up for a transaction's replies: they go out together when the last is due
        // (a USB adapter hands the host its bytes in chunks too), never before.
        if (const auto due = bus->next_due()) {
          wait = std::clamp(std::max(*due, bus->transaction_end()) - now, Duration{0}, wait);
        }
        fd = master.get();
      }
      const timespec ts{static_cast<time_t>(wait.count() / 1'000'000'000),
                        static_cast<long>(wait.count() % 1'000'000'000)};
      pollfd pfd{fd, POLLIN, 0};
      if (fd >= 0) {
        ::ppoll(&pfd, 1, &ts, nullptr);
      } else {
        ::nanosleep(&ts, nullptr);
      }

      std::lock_guard lock(mutex);
      const TimePoint now = clock.now();
      send_due(out, now);  // before the servo steps, whose physics would hold them up
      if (now - last > std::chrono::seconds(1)) {
        stats.steps_skipped += static_cast<std::uint64_t>((now - last) / options.step);
        last = now - options.step;
      }
      while (now - last >= options.step) {
        bus->step(step_s);
        if (options.after_step) options.after_step(options.step);
        last += options.step;
      }
      scheduled_faults();
      if (!master) continue;
      bool received = false;
      if ((pfd.revents & POLLIN) != 0) {
        for (;;) {
          const ssize_t n = ::read(master.get(), in.data(), in.size());
          if (n <= 0) break;
          bus->receive(std::span(in.data(), static_cast<std::size_t>(n)),
                       tty_line_baud(slave.get()), now);
          received = true;
        }
      }
      if (received) {
        finish_transaction(out);
      } else {
        send_due(out, now);
      }
    }
  }

  // The replies to a request go out from the same hold of the lock that took the request in, so
  // a with_bus() caller (a camera frame rendering the world) cannot come between them and make
  // them late. Holds it at most kMaxHold; a longer transaction is left to the poll's wait.
  void finish_transaction(std::span<std::uint8_t> out) {
    static constexpr Duration kMaxHold = std::chrono::milliseconds(20);
    const Duration left = bus->transaction_end() - clock.now();
    if (left > Duration{0} && left <= kMaxHold) std::this_thread::sleep_for(left);
    send_due(out, clock.now());
  }

  void send_due(std::span<std::uint8_t> out, TimePoint now) {
    if (!master) return;
    for (;;) {
      const std::size_t n = bus->transmit(out, now);
      if (n == 0) break;
      const ssize_t w = ::write(master.get(), out.data(), n);
      if (w < static_cast<ssize_t>(n))
        stats.bytes_dropped += n - static_cast<std::size_t>(std::max<ssize_t>(w, 0));
    }
  }

  void scheduled_faults() {
    const auto& unplug = bus->faults().unplug;
    if (!unplug) return;
    const double t = bus->time_s();
    if (!unplug_done && t >= unplug->at_s) {
      unplug_done = true;
      ++stats.unplugs;
      close_locked();
    }
    if (unplug_done && !replug_done && t >= unplug->at_s + unplug->duration_s) {
      replug_done = true;
      open_locked();
    }
  }
};

PtyServer::PtyServer(std::unique_ptr<ServoBus> bus, const Clock& clock, PtyServerOptions options)
    : impl_(std::make_unique<Impl>(std::move(bus), clock, std::move(options))) {
  impl_->bus->set_timing(impl_->options.timing);
  impl_->open_locked();
  impl_->thread = std::jthread([this](const std::stop_token& stop) { impl_->run(stop); });
  if (impl_->options.realtime_priority > 0) {
    sched_param p{};
    p.sched_priority = impl_->options.realtime_priority;
    (void)pthread_setschedparam(impl_->thread.native_handle(), SCHED_FIFO,
                                &p);  // best effort, like the loop's
  }
}

PtyServer::~PtyServer() {
  impl_->thread.request_stop();
  if (impl_->thread.joinable()) impl_->thread.join();
  std::lock_guard lock(impl_->mutex);
  impl_->close_locked();
}

std::string PtyServer::path() const {
  if (!impl_->options.link_path.empty()) return impl_->options.link_path;
  return device_path();
}

std::string PtyServer::device_path() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->device;
}

void PtyServer::unplug() {
  std::lock_guard lock(impl_->mutex);
  if (!impl_->master) return;
  ++impl_->stats.unplugs;
  impl_->close_locked();
}

void PtyServer::plug() {
  std::lock_guard lock(impl_->mutex);
  if (!impl_->master) impl_->open_locked();
}

bool PtyServer::plugged() const {
  std::lock_guard lock(impl_->mutex);
  return static_cast<bool>(impl_->master);
}

void PtyServer::with_bus(const std::function<void(ServoBus&)>& f) {
  std::lock_guard lock(impl_->mutex);
  f(*impl_->bus);
}

PtyStats PtyServer::stats() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->stats;
}

}  // namespace armlab::sim
