// The scan finds servos left at a non-default baud rate and ID: over the emulator's pty (as
// `armlabd servo scan` runs it) and, ID by ID, in lockstep on the memory link.

#include "armlab/dynamixel/scan.hpp"

#include <gtest/gtest.h>

#include <memory>

#include "armlab/dynamixel/memory_transport.hpp"
#include "armlab/dynamixel/serial_transport.hpp"
#include "armlab/servo_emulator/memory_servo_link.hpp"
#include "armlab/servo_emulator/pty_server.hpp"

namespace armlab::dynamixel {
namespace {

std::unique_ptr<sim::ServoBus> two_servos() {
  auto bus = std::make_unique<sim::ServoBus>();
  sim::ServoConfig a;
  a.model = Model::kXl430W250;
  a.id = 9;
  a.baud_rate = 2;  // 115200
  bus->add(a);
  sim::ServoConfig b;
  b.model = Model::kXm430W350;
  b.id = 1;
  b.baud_rate = 3;  // 1 Mbps
  bus->add(b);
  return bus;
}

TEST(Scan, FindsServosAtEveryBaudRateOverThePty) {
  MonotonicClock clock;
  sim::PtyServer server(two_servos(), clock);
  SerialOptions options;
  options.usb_serial_sysfs = "/nonexistent";
  options.margin = std::chrono::milliseconds(50);  // a loaded host may be slow to answer
  SerialTransport port(server.path(), options, clock);
  Bus bus(port);
  const std::uint32_t bauds[] = {57600, 115200, 1000000};
  const std::vector<FoundServo> found = scan(bus, bauds, false);
  ASSERT_EQ(found.size(), 2u);
  EXPECT_EQ(found[0].id, 9);
  EXPECT_EQ(found[0].baud, 115200u);
  EXPECT_EQ(found[0].model_number, 1060);
  EXPECT_EQ(found[1].id, 1);
  EXPECT_EQ(found[1].baud, 1000000u);
  EXPECT_EQ(found[1].model_number, 1020);
}

TEST(Scan, IdByIdInLockstep) {
  VirtualClock clock;
  MemoryLink link(clock, 57600);
  auto servos = two_servos();
  sim::MemoryServoLink emulator(*servos, link.device);
  Bus bus(link.host);
  const std::uint32_t bauds[] = {115200};
  const std::vector<FoundServo> found = scan(bus, bauds, true);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].id, 9);
  EXPECT_EQ(found[0].firmware, 46);
}

}  // namespace
}  // namespace armlab::dynamixel
