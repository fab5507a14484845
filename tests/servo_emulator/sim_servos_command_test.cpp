// `armlabd sim servos` as people run it: it prints the tty path, a Dynamixel client finds the
// arm's seven servos there, and SIGTERM stops it cleanly.
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <csignal>
#include <cstdio>
#include <string>

#include "armlab/dynamixel/bus.hpp"
#include "armlab/dynamixel/serial_transport.hpp"
#include "support/command.hpp"
#include "support/property.hpp"

extern char** environ;

namespace armlab::sim {
namespace {

namespace dxl = dynamixel;

using armlab::testing::ChildProcess;

std::vector<std::string> sim_servos(const std::vector<std::string>& extra) {
  std::vector<std::string> args{ARMLABD_PATH, "sim", "servos", "--config",
                                armlab::testing::source_path("config")};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

TEST(SimServosCommand, ServesTheArmsSevenServosUntilSigterm) {
  ChildProcess child(sim_servos({"--faults", "seed=3"}));
  const std::string path = child.line();
  ASSERT_EQ(path.rfind("/dev/pts/", 0), 0u) << "first line: " << path;
  std::string listing;
  for (std::string l = child.line(); !l.empty() && l.find("stops") == std::string::npos;
       l = child.line()) {
    listing += l + "\n";
  }
  EXPECT_NE(listing.find("ID   3  XM430-W350  1000000 baud  reversed  shadow of ID 2"),
            std::string::npos)
      << listing;

  MonotonicClock clock;
  dxl::SerialTransport port(path, dxl::SerialOptions{}, clock);
  dxl::Bus bus(port);
  std::array<std::uint8_t, 16> ids{};
  std::array<dxl::PingReply, 16> replies{};
  ASSERT_EQ(bus.ping_all(ids, replies), 7u);
  for (std::size_t i = 0; i < 7; ++i) EXPECT_EQ(ids[i], i + 1);

  EXPECT_EQ(child.stop(SIGTERM), 0);
  EXPECT_EQ(child.line().rfind("stopped: ", 0), 0u);
}

TEST(SimServosCommand, ABadFaultSpecIsAUsageError) {
  ChildProcess child(sim_servos({"--faults", "drop=2"}));
  EXPECT_EQ(child.line(), "") << "it prints no pty";
  EXPECT_EQ(child.stop(0), 64);
}

}  // namespace
}  // namespace armlab::sim
