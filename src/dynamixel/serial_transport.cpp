#include "armlab/dynamixel/serial_transport.hpp"

#include <fcntl.h>
#include <libserial/SerialPort.h>
#include <linux/serial.h>
#include <poll.h>
#include <pty.h>
#include <spdlog/spdlog.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>

#include "armlab/dynamixel/control_table.hpp"
#include "termios2_baud.hpp"

namespace armlab::dynamixel {

namespace {

// libserial's Close() restores the settings it saved and throws when it cannot; from a destructor
// that throw would end the process.
void close_quietly(LibSerial::SerialPort& port) {
  if (!port.IsOpen()) return;
  const int fd = port.GetFileDescriptor();
  try {
    port.Close();
    return;
  } catch (const std::exception&) {
    // After a hang-up (adapter unplugged, pty closed) libserial cannot restore the old settings,
    // throws, and keeps the descriptor, so its own destructor would throw again. Put a live
    // terminal under that descriptor number so the restore succeeds and the close goes through.
  }
  int master = -1;
  int slave = -1;
  if (openpty(&master, &slave, nullptr, nullptr, nullptr) == 0) {
    dup2(slave, fd);
    ::close(slave);
    try {
      port.Close();
    } catch (const std::exception&) {
      // Nothing more can be done about a port that cannot be closed.
    }
    ::close(master);
  }
}

// A serial port is a terminal: anything else (/dev/null, a regular file, a directory) fails the
// first termios ioctl inside libserial, which then cannot close what it opened. Found here first.
void check_is_terminal(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  const int open_error = errno;
  if (fd < 0 && open_error != EISDIR) {
    throw TransportError(
        path, std::string("cannot open: ") + std::strerror(open_error) +
                  " (is the adapter plugged in, and is your user in the dialout group?)");
  }
  const bool terminal = fd >= 0 && ::isatty(fd) == 1;
  const int error = fd >= 0 ? errno : open_error;
  if (fd >= 0) ::close(fd);
  if (!terminal) {
    throw TransportError(path, std::string("not a serial port (") + std::strerror(error) +
                                   "): give the servo adapter's tty, e.g. /dev/ttyUSB0, or the pty "
                                   "path `armlabd sim servos` prints");
  }
}

}  // namespace

struct SerialTransport::Port {
  Port() = default;
  Port(const Port&) = delete;
  Port& operator=(const Port&) = delete;
  ~Port() { close_quietly(port); }
  LibSerial::SerialPort port;
  int fd = -1;
};

namespace {

std::optional<LibSerial::BaudRate> libserial_rate(std::uint32_t baud) {
  using LibSerial::BaudRate;
  switch (baud) {
    case 9600:
      return BaudRate::BAUD_9600;
    case 57600:
      return BaudRate::BAUD_57600;
    case 115200:
      return BaudRate::BAUD_115200;
    case 1000000:
      return BaudRate::BAUD_1000000;
    case 2000000:
      return BaudRate::BAUD_2000000;
    case 3000000:
      return BaudRate::BAUD_3000000;
    case 4000000:
      return BaudRate::BAUD_4000000;
    default:
      return std::nullopt;
  }
}

std::string device_name_of(const std::string& path) {
  std::error_code ec;
  const auto resolved = std::filesystem::canonical(path, ec);
  return (ec ? std::filesystem::path(path) : resolved).filename().string();
}

// One warning per device per process: the daemon reopens ports on reconnect.
void warn_once(const std::string& device, const std::string& message) {
  static std::mutex mutex;
  static std::set<std::string> warned;
  const std::lock_guard lock(mutex);
  if (warned.insert(device).second) spdlog::warn("{}", message);
}

timespec to_timespec(Duration d) {
  const auto ns = d.count();
  return timespec{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
}

}  // namespace

std::optional<int> read_latency_timer(const std::string& usb_serial_sysfs,
                                      const std::string& device_name) {
  std::ifstream in(std::filesystem::path(usb_serial_sysfs) / device_name / "latency_timer");
  int ms = 0;
  if (in && (in >> ms)) return ms;
  return std::nullopt;
}

SerialTransport::SerialTransport(const std::string& path, SerialOptions options, const Clock& clock)
    : port_(std::make_unique<Port>()), clock_(clock), options_(std::move(options)) {
  info_.path = path;
  if (::access(path.c_str(), F_OK) != 0) {
    throw TransportError(path,
                         "no such device (is the adapter plugged in? `ls /dev/ttyUSB*` "
                         "lists USB serial ports; the emulator prints its pty path)");
  }
  if (::access(path.c_str(), R_OK | W_OK) != 0) {
    throw TransportError(path,
                         "permission denied (add your user to the dialout group: "
                         "`sudo usermod -aG dialout $USER`, then log in again)");
  }
  check_is_terminal(path);
  try {
    port_->port.Open(path);
    port_->port.SetCharacterSize(LibSerial::CharacterSize::CHAR_SIZE_8);
    port_->port.SetParity(LibSerial::Parity::PARITY_NONE);
    port_->port.SetStopBits(LibSerial::StopBits::STOP_BITS_1);
    port_->port.SetFlowControl(LibSerial::FlowControl::FLOW_CONTROL_NONE);
  } catch (const std::exception& e) {
    throw TransportError(path, std::string("cannot open the serial port: ") + e.what() +
                                   " (is the adapter plugged in, and is your user in the "
                                   "dialout group?)");
  }
  port_->fd = port_->port.GetFileDescriptor();
  const int fd = port_->fd;

  termios tio{};
  if (tcgetattr(fd, &tio) != 0) {
    throw TransportError(path, std::string("not a terminal: ") + std::strerror(errno));
  }
  cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (tcsetattr(fd, TCSANOW, &tio) != 0) {
    throw TransportError(path, std::string("cannot set raw mode: ") + std::strerror(errno));
  }
  const int flags = fcntl(fd, F_GETFL);
  if (flags < 0 || fcntl(fd, F_SETFL, flags | O_NONBLOCK) != 0) {
    throw TransportError(path,
                         std::string("cannot make the port non-blocking: ") + std::strerror(errno));
  }
  set_baud(options_.baud);

  if (options_.low_latency) {
    serial_struct ss{};
    if (ioctl(fd, TIOCGSERIAL, &ss) == 0) {
      ss.flags |= ASYNC_LOW_LATENCY;
      info_.low_latency = ioctl(fd, TIOCSSERIAL, &ss) == 0;
    }
  }

  info_.device_name = device_name_of(path);
  info_.latency_timer_ms = read_latency_timer(options_.usb_serial_sysfs, info_.device_name);
  if (info_.latency_timer_ms && *info_.latency_timer_ms > 1) {
    const std::string timer =
        (std::filesystem::path(options_.usb_serial_sysfs) / info_.device_name / "latency_timer")
            .string();
    info_.warning = info_.device_name + ": the USB adapter's latency timer is " +
                    std::to_string(*info_.latency_timer_ms) +
                    " ms, so every servo reply waits that long. Set it to 1 ms: `echo 1 | sudo "
                    "tee " +
                    timer +
                    "`, or for good with a udev rule: ACTION==\"add\", SUBSYSTEM==\"usb-serial\", "
                    "DRIVER==\"ftdi_sio\", ATTR{latency_timer}=\"1\"";
    warn_once(info_.device_name, info_.warning);
  }
  discard_input();
}

SerialTransport::~SerialTransport() = default;

void SerialTransport::set_baud(std::uint32_t baud) {
  if (!baud_register(baud)) {
    throw TransportError(info_.path, "unsupported baud rate " + std::to_string(baud) +
                                         " (X430 servos run at 9600, 57600, 115200, 1M, 2M, 3M, "
                                         "4M or 4.5M)");
  }
  const auto rate = libserial_rate(baud);
  try {
    if (rate) {
      port_->port.SetBaudRate(*rate);
    } else if (!detail::set_custom_baud(port_->fd, baud)) {
      throw TransportError(info_.path, "the driver refused " + std::to_string(baud) +
                                           " baud: " + std::strerror(errno));
    }
  } catch (const TransportError&) {
    throw;
  } catch (const std::exception& e) {
    throw TransportError(info_.path, "cannot set " + std::to_string(baud) + " baud: " + e.what());
  }
  baud_ = baud;
}

Duration SerialTransport::response_margin() const {
  const int timer_ms = info_.latency_timer_ms.value_or(1);
  return std::chrono::milliseconds(timer_ms) + options_.margin;
}

TransportStatus SerialTransport::write(std::span<const std::uint8_t> bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(port_->fd, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN)
      return errno == EIO ? TransportStatus::kClosed : TransportStatus::kIoError;
    // The output queue is full: wait for room, as long as the rest takes on the wire and then
    // some, before calling it a timeout.
    pollfd pfd{port_->fd, POLLOUT, 0};
    const timespec ts =
        to_timespec(wire_time(baud_, bytes.size() - done) + std::chrono::milliseconds(50));
    const int r = ppoll(&pfd, 1, &ts, nullptr);
    if (r == 0) return TransportStatus::kTimeout;
    if (r < 0 && errno != EINTR) return TransportStatus::kIoError;
    if (r > 0 && (pfd.revents & (POLLHUP | POLLERR)) != 0) return TransportStatus::kClosed;
  }
  return TransportStatus::kOk;
}

ReadResult SerialTransport::read(std::span<std::uint8_t> out, TimePoint deadline) {
  bool hung_up = false;
  for (;;) {
    const ssize_t n = ::read(port_->fd, out.data(), out.size());
    if (n > 0) return {TransportStatus::kOk, static_cast<std::size_t>(n)};
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN) {
      return {errno == EIO ? TransportStatus::kClosed : TransportStatus::kIoError, 0};
    }
    // Nothing to read although poll said the line hung up: the far end is gone.
    if (hung_up) return {TransportStatus::kClosed, 0};
    const Duration remaining = deadline - clock_.now();
    if (remaining <= Duration{0}) return {TransportStatus::kTimeout, 0};
    pollfd pfd{port_->fd, POLLIN, 0};
    const timespec ts = to_timespec(remaining);
    const int r = ppoll(&pfd, 1, &ts, nullptr);
    if (r < 0 && errno != EINTR) return {TransportStatus::kIoError, 0};
    hung_up = r > 0 && (pfd.revents & (POLLHUP | POLLERR)) != 0;
  }
}

void SerialTransport::discard_input() {
  tcflush(port_->fd, TCIFLUSH);
}

}  // namespace armlab::dynamixel
