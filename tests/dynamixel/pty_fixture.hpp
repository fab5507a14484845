#pragma once
// Test helper: a pty pair for serial transport tests. The transport opens the slave by path; the
// test plays the device on the master.

#include <gtest/gtest.h>
#include <pty.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "armlab/core/clock.hpp"
#include "armlab/dynamixel/serial_transport.hpp"

namespace armlab::dynamixel::testing {

class Pty : public ::testing::Test {
 protected:
  void SetUp() override {
    char name[128];
    ASSERT_EQ(openpty(&master_, &slave_, name, nullptr, nullptr), 0);
    path_ = name;
  }
  void TearDown() override {
    if (master_ >= 0) close(master_);
    if (slave_ >= 0) close(slave_);
  }
  SerialOptions options() {
    SerialOptions o;
    o.usb_serial_sysfs = (std::filesystem::temp_directory_path() / "armlab-no-sysfs").string();
    return o;
  }
  int master_ = -1;
  int slave_ = -1;
  std::string path_;
  MonotonicClock clock_;
};

}  // namespace armlab::dynamixel::testing
