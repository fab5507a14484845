#pragma once
// Shared pieces of the emulator tests: servo set-ups and a checked register read through the Bus.

#include <gtest/gtest.h>

#include <array>
#include <cstdint>

#include "armlab/dynamixel/bus.hpp"
#include "armlab/servo_emulator/servo_bus.hpp"

namespace armlab::sim::testing {

// A servo as the arm runs them: 1 Mbps (Baud Rate 3), Return Delay Time 0.
inline ServoConfig servo_at(std::uint8_t id, Model model = Model::kXm430W350,
                            std::uint8_t baud = 3) {
  ServoConfig c;
  c.id = id;
  c.model = model;
  c.baud_rate = baud;
  c.return_delay_time = 0;
  return c;
}

// The six arm servos the control loop reads (IDs 1, 2, 4, 5, 6, 7; XM430 at 2 and 4).
inline constexpr std::array<std::uint8_t, 6> kArmIds{1, 2, 4, 5, 6, 7};
inline void add_arm_servos(ServoBus& bus, std::uint8_t baud = 3) {
  for (std::uint8_t id : kArmIds) {
    bus.add(servo_at(id, (id == 2 || id == 4) ? Model::kXm430W350 : Model::kXl430W250, baud));
  }
}

// Reads a register through the Bus, failing the test (and returning -999999) if it cannot.
inline std::int64_t read_register(dynamixel::Bus& host, std::uint8_t id, std::uint16_t address,
                                  std::uint8_t size, bool is_signed = false) {
  std::int64_t v = -999999;
  const dynamixel::BusResult r = host.read_value(id, address, size, v, is_signed);
  EXPECT_TRUE(r.ok()) << "read ID " << int(id) << " address " << address << ": "
                      << dynamixel::to_string(r.error);
  return v;
}

}  // namespace armlab::sim::testing
