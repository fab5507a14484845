// Transports: the in-memory link (synchronous peer, no threads) and the serial port over a real
// pseudo-terminal.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "armlab/dynamixel/bus.hpp"
#include "armlab/dynamixel/memory_transport.hpp"
#include "armlab/dynamixel/serial_transport.hpp"
#include "dynamixel/termios2_baud.hpp"
#include "pty_fixture.hpp"

namespace armlab::dynamixel {
namespace {

using namespace std::chrono_literals;
using testing::Pty;

TEST(WireTime, IsTenBitsPerByte) {
  EXPECT_EQ(wire_time(1'000'000, 10), 100us);
  EXPECT_EQ(wire_time(57600, 576), 100ms);
  EXPECT_EQ(wire_time(0, 10), 0ns);
}

// Echoes every arrival back, doubled, from inside the host's write().
class Doubler final : public MemoryListener {
 public:
  void on_receive(MemoryEndpoint& endpoint) override {
    ++calls;
    std::uint8_t buf[64];
    const ReadResult r = endpoint.read(buf, TimePoint{0});
    for (std::size_t i = 0; i < r.size; ++i) buf[i] = static_cast<std::uint8_t>(buf[i] * 2);
    EXPECT_EQ(endpoint.write({buf, r.size}), TransportStatus::kOk);
  }
  int calls = 0;
};

TEST(MemoryLinkTest, APeerAnswersInsideTheWriteSoTheReplyIsWaiting) {
  VirtualClock clock;
  MemoryLink link(clock, 1'000'000);
  Doubler peer;
  link.device.set_listener(&peer);
  const std::uint8_t out[] = {1, 2, 3};
  ASSERT_EQ(link.host.write(out), TransportStatus::kOk);
  EXPECT_EQ(peer.calls, 1);
  EXPECT_EQ(link.host.available(), 3u);
  std::uint8_t in[8];
  const ReadResult r = link.host.read(in, clock.now());
  ASSERT_EQ(r.status, TransportStatus::kOk);
  ASSERT_EQ(r.size, 3u);
  EXPECT_EQ(in[2], 6);
  EXPECT_EQ(link.host.traffic().bytes_sent, 3u);
  EXPECT_EQ(link.device.traffic().bytes_sent, 3u);
}

TEST(MemoryLinkTest, ReadsWithNothingThereTimeOutAtOnce) {
  VirtualClock clock;
  MemoryLink link(clock, 1'000'000);
  std::uint8_t in[8];
  const ReadResult r = link.host.read(in, clock.now() + 1s);
  EXPECT_EQ(r.status, TransportStatus::kTimeout);
  EXPECT_EQ(r.size, 0u);
}

TEST(MemoryLinkTest, ADisconnectedLinkReportsClosed) {
  VirtualClock clock;
  MemoryLink link(clock, 1'000'000);
  link.host.connect(nullptr);
  EXPECT_EQ(link.device.peer(), nullptr);
  const std::uint8_t out[] = {1};
  EXPECT_EQ(link.host.write(out), TransportStatus::kClosed);
  std::uint8_t in[1];
  EXPECT_EQ(link.host.read(in, clock.now()).status, TransportStatus::kClosed);
  link.host.connect(&link.device);
  EXPECT_EQ(link.host.write(out), TransportStatus::kOk);
  EXPECT_EQ(link.device.available(), 1u);
}

TEST(MemoryLinkTest, OverflowIsDroppedAndCountedAndDiscardEmpties) {
  VirtualClock clock;
  MemoryLink link(clock, 1'000'000);
  std::vector<std::uint8_t> big(MemoryEndpoint::kCapacity + 5, 7);
  ASSERT_EQ(link.host.write(big), TransportStatus::kOk);
  EXPECT_EQ(link.device.available(), MemoryEndpoint::kCapacity);
  EXPECT_EQ(link.device.traffic().bytes_dropped, 5u);
  link.device.discard_input();
  EXPECT_EQ(link.device.available(), 0u);
}

TEST(MemoryLinkTest, ReplyTimeoutIsWireTimeOfBothDirections) {
  VirtualClock clock;
  MemoryLink link(clock, 1'000'000);
  EXPECT_EQ(link.host.reply_timeout(14, 15), 290us);
  EXPECT_EQ(link.host.reply_timeout(14, 15, 20us), 310us);
  link.host.set_baud(4'000'000);
  EXPECT_EQ(link.host.reply_timeout(14, 15), 72500ns);
  EXPECT_EQ(link.device.peer()->baud(), 4'000'000u);
}

TEST_F(Pty, BytesTravelBothWays) {
  SerialTransport port(path_, options(), clock_);
  const std::uint8_t ping[] = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01, 0x19, 0x4E};
  ASSERT_EQ(port.write(ping), TransportStatus::kOk);
  std::uint8_t got[16];
  ASSERT_EQ(::read(master_, got, sizeof got), 10);
  EXPECT_EQ(got[9], 0x4E);

  const std::uint8_t reply[] = {0x55, 0x00, 0xFD};
  ASSERT_EQ(::write(master_, reply, sizeof reply), 3);
  std::size_t n = 0;
  while (n < 3) {
    const ReadResult r = port.read(std::span(got).subspan(n), clock_.now() + 1s);
    ASSERT_EQ(r.status, TransportStatus::kOk);
    n += r.size;
  }
  EXPECT_EQ(got[2], 0xFD);  // raw: no byte is translated
}

TEST_F(Pty, AReadWithNothingComingTimesOut) {
  SerialTransport port(path_, options(), clock_);
  std::uint8_t got[4];
  const ReadResult r = port.read(got, clock_.now() + 2ms);
  EXPECT_EQ(r.status, TransportStatus::kTimeout);
  EXPECT_EQ(r.size, 0u);
}

TEST_F(Pty, DiscardDropsStaleInput) {
  SerialTransport port(path_, options(), clock_);
  const std::uint8_t stale[] = {1, 2, 3};
  ASSERT_EQ(::write(master_, stale, sizeof stale), 3);
  // Wait until the bytes have crossed the pty, then throw them away.
  pollfd pfd{slave_, POLLIN, 0};
  ASSERT_EQ(poll(&pfd, 1, 1000), 1);
  port.discard_input();
  std::uint8_t got[4];
  EXPECT_EQ(port.read(got, clock_.now() + 1ms).status, TransportStatus::kTimeout);
}

TEST_F(Pty, SetsStandardAndTermios2BaudRates) {
  SerialOptions o = options();
  o.baud = 57600;
  SerialTransport port(path_, o, clock_);
  termios tio{};
  ASSERT_EQ(tcgetattr(slave_, &tio), 0);
  EXPECT_EQ(cfgetospeed(&tio), static_cast<speed_t>(B57600));
  port.set_baud(4'500'000);
  EXPECT_EQ(port.baud(), 4'500'000u);
  EXPECT_EQ(detail::get_baud(slave_), 4'500'000u);
  port.set_baud(1'000'000);
  ASSERT_EQ(tcgetattr(slave_, &tio), 0);
  EXPECT_EQ(cfgetospeed(&tio), static_cast<speed_t>(B1000000));
  EXPECT_THROW(port.set_baud(12345), TransportError);
}

TEST_F(Pty, TheTimeoutScalesWithBaudAndBytes) {
  SerialOptions o = options();
  o.margin = 1ms;
  SerialTransport port(path_, o, clock_);
  // No latency timer on a pty: 1 ms assumed, plus the margin.
  EXPECT_EQ(port.response_margin(), 2ms);
  EXPECT_EQ(port.reply_timeout(14, 150), 2ms + 1640us);
  port.set_baud(4'000'000);
  EXPECT_EQ(port.reply_timeout(14, 150), 2ms + 410us);
}

TEST_F(Pty, ALatencyTimerAbove1msIsReportedWithTheFix) {
  const auto root =
      std::filesystem::temp_directory_path() / ("armlab-sysfs-" + std::to_string(::getpid()));
  const std::string device = std::filesystem::path(path_).filename().string();
  std::filesystem::create_directories(root / device);
  std::ofstream(root / device / "latency_timer") << "16\n";
  SerialOptions o = options();
  o.usb_serial_sysfs = root.string();
  o.margin = 0ms;
  SerialTransport port(path_, o, clock_);
  EXPECT_EQ(port.info().latency_timer_ms, 16);
  EXPECT_NE(port.info().warning.find("16 ms"), std::string::npos) << port.info().warning;
  EXPECT_NE(port.info().warning.find("echo 1"), std::string::npos);
  EXPECT_EQ(port.response_margin(), 16ms);

  std::ofstream(root / device / "latency_timer") << "1\n";
  SerialTransport fixed(path_, o, clock_);
  EXPECT_TRUE(fixed.info().warning.empty());
  std::filesystem::remove_all(root);
}

TEST_F(Pty, AClosedFarEndReportsClosed) {
  SerialTransport port(path_, options(), clock_);
  close(slave_);
  slave_ = -1;
  close(master_);
  master_ = -1;
  std::uint8_t got[4];
  EXPECT_EQ(port.read(got, clock_.now() + 100ms).status, TransportStatus::kClosed);
}

// A device thread on the master answers each ping with a status packet: the bus's deadlines,
// the transport's ppoll/read path and the parser together across a real tty.
TEST_F(Pty, ABusPingCrossesThePty) {
  std::atomic<bool> stop{false};
  std::thread device([&] {
    PacketParser parser;
    Packet p;
    std::uint8_t buf[64];
    while (!stop) {
      pollfd pfd{master_, POLLIN, 0};
      if (poll(&pfd, 1, 10) <= 0) continue;
      const ssize_t n = ::read(master_, buf, sizeof buf);
      if (n <= 0) break;
      (void)parser.feed({buf, static_cast<std::size_t>(n)});
      while (parser.next(p) == ParseEvent::kPacket) {
        const std::uint8_t params[] = {0xFC, 0x03, 0x2E};
        std::uint8_t out[32];
        const Encoded e = encode_status(p.id, ErrorByte{}, params, out);
        (void)::write(master_, out, e.size);
      }
    }
  });
  SerialOptions o = options();
  o.margin = 500ms;  // a loaded test machine may be slow to run the device thread
  SerialTransport port(path_, o, clock_);
  Bus bus(port);
  PingReply reply;
  const BusResult r = bus.ping(5, &reply);
  stop = true;
  device.join();
  ASSERT_TRUE(r.ok()) << to_string(r.error);
  EXPECT_EQ(reply.model_number, 1020);
  EXPECT_EQ(r.id, 5);
}

TEST(SerialTransportTest, AMissingDeviceThrowsWithThePath) {
  MonotonicClock clock;
  try {
    SerialTransport port("/dev/armlab-no-such-tty", SerialOptions{}, clock);
    FAIL() << "opened a missing device";
  } catch (const TransportError& e) {
    EXPECT_EQ(e.path(), "/dev/armlab-no-such-tty");
    EXPECT_NE(std::string(e.what()).find("plugged in"), std::string::npos) << e.what();
  }
}

// /dev/null, a regular file and a folder are not ttys: each is refused with the path and the
// reason, where libserial's own failure used to end the process.
TEST(SerialTransportTest, APathThatIsNotATerminalIsRefusedAsNotASerialPort) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("armlab_not_a_tty_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string file = (dir / "plain").string();
  std::ofstream(file) << "not a tty\n";
  MonotonicClock clock;
  for (const std::string& path :
       {std::string("/dev/null"), std::string("/dev/zero"), file, dir.string()}) {
    try {
      SerialTransport port(path, SerialOptions{}, clock);
      ADD_FAILURE() << "opened " << path << " as a serial port";
    } catch (const TransportError& e) {
      EXPECT_EQ(e.path(), path);
      EXPECT_EQ(std::string(e.what()).rfind(path + ": not a serial port (", 0), 0u) << e.what();
    }
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace armlab::dynamixel
