// The emulator behind a real pseudo-terminal, driven by the project's serial transport and Bus at
// 1 Mbps settings: what a client sees when it opens the emulated arm like /dev/ttyUSB0.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cstring>
#include <filesystem>
#include <thread>

#include "armlab/dynamixel/bus.hpp"
#include "armlab/dynamixel/codec.hpp"
#include "armlab/dynamixel/serial_transport.hpp"
#include "armlab/servo_emulator/pty_server.hpp"
#include "rig.hpp"

namespace armlab::sim {
namespace {

namespace dxl = dynamixel;
namespace reg = dynamixel::reg;
using dxl::BusError;
using namespace std::chrono_literals;

using testing::read_register;
using testing::servo_at;

std::unique_ptr<ServoBus> six_servos(std::uint8_t baud = 3) {
  auto bus = std::make_unique<ServoBus>();
  testing::add_arm_servos(*bus, baud);
  return bus;
}

// Generous reply margin: these tests check behaviour, not timing, and must not fail because the
// emulator thread was not scheduled for a few ms on a loaded machine.
dxl::SerialOptions patient() {
  dxl::SerialOptions o;
  o.margin = 50ms;
  return o;
}

struct PtyRig {
  explicit PtyRig(std::unique_ptr<ServoBus> bus, PtyServerOptions options = {})
      : server(std::move(bus), clock, std::move(options)),
        port(server.path(), patient(), clock),
        host(port) {}
  MonotonicClock clock;
  PtyServer server;
  dxl::SerialTransport port;
  dxl::Bus host;
};

TEST(PtyServer, ServesATtyThatTheSerialTransportOpens) {
  PtyRig rig(six_servos());
  EXPECT_EQ(rig.server.path().rfind("/dev/pts/", 0), 0u) << rig.server.path();
  dxl::PingReply reply;
  ASSERT_TRUE(rig.host.ping(2, &reply).ok());
  EXPECT_EQ(reply.model_number, 1020);
  ASSERT_TRUE(rig.host.ping(7, &reply).ok());
  EXPECT_EQ(reply.model_number, 1060);
  std::array<std::uint8_t, 8> ids{};
  std::array<dxl::PingReply, 8> replies{};
  ASSERT_EQ(rig.host.ping_all(ids, replies), 6u);
  EXPECT_EQ(ids[0], 1);
  EXPECT_EQ(ids[5], 7);
}

TEST(PtyServer, EveryInstructionWorksAt1Mbps) {
  auto bus = six_servos();
  ServoConfig ext = servo_at(9);
  ext.operating_mode = static_cast<std::uint8_t>(dxl::OperatingMode::kExtendedPosition);
  bus->add(ext);
  PtyRig rig(std::move(bus));
  dxl::Bus& h = rig.host;
  // write / read
  ASSERT_TRUE(h.write_value(2, reg::kProfileVelocity, 4, 150).ok());
  EXPECT_EQ(read_register(h, 2, reg::kProfileVelocity, 4), 150);
  // reg write / action
  const std::array<std::uint8_t, 4> accel{20, 0, 0, 0};
  ASSERT_TRUE(h.reg_write(2, reg::kProfileAcceleration, accel).ok());
  EXPECT_EQ(read_register(h, 2, reg::kProfileAcceleration, 4), 0);
  ASSERT_TRUE(h.action(2).ok());
  EXPECT_EQ(read_register(h, 2, reg::kProfileAcceleration, 4), 20);
  // sync write + sync read of the control loop's state
  const auto& ids = testing::kArmIds;
  std::array<std::uint8_t, 6> torque{1, 1, 1, 1, 1, 1};
  ASSERT_TRUE(h.sync_write(reg::kTorqueEnable, 1, ids, torque).ok());
  std::array<std::uint8_t, 24> goals{};
  for (std::size_t i = 0; i < 6; ++i) dxl::put_u32(goals.data() + 4 * i, 2048 + 100 * (i + 1));
  ASSERT_TRUE(h.sync_write(reg::kGoalPosition, 4, ids, goals).ok());
  std::array<std::uint8_t, 60> state{};
  std::array<dxl::BusResult, 6> results{};
  ASSERT_TRUE(h.sync_read(reg::kGoalPosition, 4, ids, state, results).ok());
  EXPECT_EQ(std::memcmp(state.data(), goals.data(), goals.size()), 0);
  ASSERT_TRUE(h.sync_read(reg::kStateReadAddress, reg::kStateReadLength, ids, state, results).ok());
  // fast sync read
  std::array<std::uint8_t, 24> fast{};
  ASSERT_TRUE(h.fast_sync_read(reg::kGoalPosition, 4, ids, fast, results).ok());
  EXPECT_EQ(fast, goals);
  // bulk write / bulk read
  const std::array<std::uint8_t, 1> led{1};
  const std::array<std::uint8_t, 2> pwm{0x00, 0x02};
  const std::array<dxl::BulkWriteItem, 2> writes{dxl::BulkWriteItem{1, reg::kLed, led},
                                                 dxl::BulkWriteItem{5, reg::kPwmLimit, pwm}};
  ASSERT_TRUE(h.write_value(5, reg::kTorqueEnable, 1, 0).ok());
  ASSERT_TRUE(h.bulk_write(writes).ok());
  const std::array<dxl::BulkReadItem, 2> reads{dxl::BulkReadItem{1, reg::kLed, 1},
                                               dxl::BulkReadItem{5, reg::kPwmLimit, 2}};
  std::array<std::uint8_t, 3> bulk{};
  std::array<dxl::BusResult, 2> bulk_results{};
  ASSERT_TRUE(h.bulk_read(reads, bulk, bulk_results).ok());
  EXPECT_EQ(bulk[0], 1);
  EXPECT_EQ(dxl::get_u16(bulk.data() + 1), 512);
  // clear, on the extended-position servo
  ASSERT_TRUE(h.clear(9).ok());
  // reboot: torque comes back off
  ASSERT_TRUE(h.reboot(4).ok());
  EXPECT_EQ(read_register(h, 4, reg::kTorqueEnable, 1), 0);
  // factory reset of one servo: gone from 1 Mbps, back as ID 1 at 57600
  ASSERT_TRUE(h.factory_reset(9, dxl::ResetScope::kEverything, dxl::FactoryReset::kAllowed).ok());
  EXPECT_EQ(h.ping(9).error, BusError::kTimeout);
  rig.port.set_baud(57600);
  dxl::PingReply reply;
  ASSERT_TRUE(h.ping(1, &reply).ok());
  EXPECT_EQ(reply.model_number, 1020);  // the reset servo 9, not the XL at ID 1 (still at 1 Mbps)
}

TEST(PtyServer, ErrorRepliesComeBackOverThePty) {
  PtyRig rig(six_servos());
  dxl::Bus& h = rig.host;
  ASSERT_TRUE(h.write_value(2, reg::kTorqueEnable, 1, 1).ok());
  dxl::BusResult r = h.write_value(2, reg::kOperatingMode, 1, 1);
  EXPECT_EQ(r.error, BusError::kServoError);
  EXPECT_EQ(r.servo_error(), dxl::ServoError::kAccess);
  r = h.write_value(2, reg::kStatusReturnLevel, 1, 7);
  EXPECT_EQ(r.servo_error(), dxl::ServoError::kDataRange);

  // A corrupted instruction: the servo answers with a CRC error.
  std::array<std::uint8_t, 32> frame{};
  const std::array<std::uint8_t, 1> led{1};
  const auto e = dxl::encode_write(2, reg::kLed, led, frame);
  frame[8] ^= 0x04;  // a bit of the address, so the CRC no longer matches
  rig.port.discard_input();
  ASSERT_EQ(rig.port.write(std::span(frame.data(), e.size)), dxl::TransportStatus::kOk);
  dxl::PacketParser parser;
  dxl::Packet packet;
  bool got = false;
  const TimePoint deadline = rig.clock.now() + 50ms;
  std::array<std::uint8_t, 64> in{};
  while (!got && rig.clock.now() < deadline) {
    const dxl::ReadResult rr = rig.port.read(in, deadline);
    parser.feed(std::span(in.data(), rr.size));
    got = parser.next(packet) == dxl::ParseEvent::kPacket;
  }
  ASSERT_TRUE(got);
  EXPECT_EQ(packet.id, 2);
  EXPECT_EQ(packet.error.error(), dxl::ServoError::kCrc);
  rig.server.with_bus([](ServoBus& bus) { EXPECT_EQ(bus.servo(2)->value(reg::kLed), 0); });
}

TEST(PtyServer, OnlyServosAtTheClientsBaudRateAnswer) {
  PtyRig rig(six_servos(1));  // everything at the factory 57600
  EXPECT_EQ(rig.host.ping(1).error, BusError::kTimeout);
  rig.port.set_baud(57600);
  EXPECT_TRUE(rig.host.ping(1).ok());
}

TEST(PtyServer, UnplugClosesTheTtyAndPlugBringsItBack) {
  const std::string link = (std::filesystem::temp_directory_path() /
                            ("armlab-emu-" + std::to_string(::getpid()) + "-ttyDXL"))
                               .string();
  PtyServerOptions options;
  options.link_path = link;
  PtyRig rig(six_servos(), options);
  EXPECT_EQ(rig.server.path(), link);
  ASSERT_TRUE(rig.host.ping(4).ok());
  rig.server.unplug();
  EXPECT_FALSE(rig.server.plugged());
  EXPECT_FALSE(std::filesystem::exists(link));
  EXPECT_EQ(rig.host.ping(4).error, BusError::kTransport);
  rig.server.plug();
  ASSERT_TRUE(std::filesystem::exists(link));
  dxl::SerialTransport again(link, patient(), rig.clock);
  dxl::Bus host(again);
  EXPECT_TRUE(host.ping(4).ok());
}

TEST(PtyServer, ScheduledUnplugFromTheFaultConfig) {
  FaultConfig f;
  f.unplug = UnplugFault{0.05, 0.1};
  auto bus = std::make_unique<ServoBus>(f);
  bus->add(servo_at(1));
  MonotonicClock clock;
  PtyServer server(std::move(bus), clock);
  ASSERT_TRUE(server.plugged());
  const TimePoint start = clock.now();
  bool saw_unplugged = false;
  while (clock.now() - start < 2s && !(saw_unplugged && server.plugged())) {
    saw_unplugged = saw_unplugged || !server.plugged();
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_TRUE(saw_unplugged);
  EXPECT_TRUE(server.plugged());
  EXPECT_EQ(server.stats().unplugs, 1u);
  dxl::SerialTransport port(server.path(), patient(), clock);
  dxl::Bus host(port);
  EXPECT_TRUE(host.ping(1).ok());
}

}  // namespace
}  // namespace armlab::sim
