// The daemon end to end, as people use it: `armlabd run` in the background (the simulated cell,
// the realtime control loop, servos behind a pty), `armlabctl` talking to its control socket,
// and SIGTERM for a controlled stop.

#include <gtest/gtest.h>

#include "daemon_process.hpp"
#include "support/property.hpp"
#include "support/sanitized.hpp"

namespace {

namespace fs = std::filesystem;
using armlab::testing::CommandRun;
using armlab::testing::Daemon;
using armlab::testing::paced_config;
using armlab::testing::run_command;

TEST(ArmlabdRun, ArmlabctlDrivesTheRunningCellAndSigtermStopsItCleanly) {
  const fs::path dir = fs::temp_directory_path() / ("armlab_run_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  Daemon daemon(dir, paced_config(dir));
  ASSERT_TRUE(daemon.wait_ready(60)) << daemon.log();

  const CommandRun status = daemon.ctl("status");
  const std::string rate = armlab::testing::kSanitized ? "100 Hz" : "200 Hz";
  EXPECT_NE(status.output.find("realtime at " + rate + ", servos on /dev/pts/"), std::string::npos)
      << status.output;
  EXPECT_NE(status.output.find("safety     idle"), std::string::npos) << status.output;

  // A move to a named pose, through the control loop, to the end.
  const CommandRun home = daemon.ctl("pose home");
  EXPECT_EQ(home.exit_code, 0) << home.output;
  EXPECT_TRUE(daemon.wait_status("moving -> idle: move finished", 20))
      << daemon.ctl("status").output;
  const CommandRun json = daemon.ctl("--json status");
  EXPECT_NE(json.output.find("\"safety\": \"idle\""), std::string::npos) << json.output;

  // E-stop: moves are refused with the reason and what to do, until a reset.
  EXPECT_EQ(daemon.ctl("estop").exit_code, 0);
  EXPECT_TRUE(daemon.wait_status("safety     e-stop", 5));
  const CommandRun refused = daemon.ctl("pose sleep");
  EXPECT_EQ(refused.exit_code, 1) << refused.output;
  EXPECT_NE(refused.output.find("e-stop"), std::string::npos) << refused.output;
  EXPECT_NE(refused.output.find("reset"), std::string::npos) << refused.output;
  EXPECT_EQ(daemon.ctl("reset").exit_code, 0);
  EXPECT_TRUE(daemon.wait_status("safety     idle", 5)) << daemon.ctl("status").output;

  // A snapshot of the running cell, written where asked.
  const CommandRun snap = daemon.ctl("snapshot " + (dir / "snap").string());
  EXPECT_EQ(snap.exit_code, 0) << snap.output;
  EXPECT_TRUE(fs::exists(dir / "snap" / "color.png"));
  EXPECT_TRUE(fs::exists(dir / "snap" / "truth.json"));

  // A usage mistake is armlabctl's (64); the daemon is not asked.
  EXPECT_EQ(daemon.ctl("pose nowhere").exit_code, 64);

  // SIGTERM: a controlled stop, exit 0, the socket file gone; armlabctl then finds no daemon (69).
  EXPECT_EQ(daemon.terminate(), 0) << daemon.log();
  EXPECT_NE(daemon.log().find("stopping: the arm brakes to rest"), std::string::npos)
      << daemon.log();
  EXPECT_NE(daemon.log().find("at the sleep pose"), std::string::npos) << daemon.log();
  EXPECT_FALSE(fs::exists(daemon.socket()));
  const CommandRun gone = daemon.ctl("status");
  EXPECT_EQ(gone.exit_code, 69) << gone.output;
  EXPECT_NE(gone.output.find("no armlabd on"), std::string::npos) << gone.output;
  fs::remove_all(dir);
}

TEST(ArmlabdRun, ASecondDaemonOnTheSameSocketIsRefused) {
  const fs::path dir = fs::temp_directory_path() / ("armlab_run2_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  Daemon first(dir);
  ASSERT_TRUE(first.wait_ready(60)) << first.log();
  const CommandRun second = run_command(std::string(ARMLABD_PATH) + " run --no-realtime --socket " +
                                        first.socket().string());
  EXPECT_EQ(second.exit_code, 1) << second.output;
  EXPECT_NE(second.output.find("another armlabd is running there"), std::string::npos)
      << second.output;
  EXPECT_EQ(first.ctl("status").exit_code, 0) << "the first one is untouched";
  EXPECT_EQ(first.terminate(), 0);
  fs::remove_all(dir);
}

}  // namespace
