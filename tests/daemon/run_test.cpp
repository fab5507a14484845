// The daemon end to end, as people use it: `armlabd run` in the background (the simulated cell,
// the realtime control loop, servos behind a pty), `armlabctl` talking to its control socket,
// and SIGTERM for a controlled stop.

#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "support/command.hpp"

namespace {

namespace fs = std::filesystem;
using armlab::testing::CommandRun;
using armlab::testing::run_command;

// armlabd run in the background, its output in a file; stopped with SIGTERM.
class Daemon {
 public:
  explicit Daemon(const fs::path& dir) : socket_(dir / "armlabd.sock"), log_(dir / "armlabd.log") {
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    const std::string socket_arg = socket_.string();
    const char* argv[] = {ARMLABD_PATH, "run", "--socket", socket_arg.c_str(), "--no-realtime", nullptr};
    if (posix_spawn(&pid_, ARMLABD_PATH, &actions, nullptr, const_cast<char* const*>(argv), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
  }
  ~Daemon() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }

  CommandRun ctl(const std::string& args) const {
    return run_command(std::string(ARMLABCTL_PATH) + " --socket " + socket_.string() + " " + args);
  }
  // Waits until armlabctl status answers (the daemon has started), at most `seconds`.
  bool wait_ready(double seconds) const {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < until) {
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
  // SIGTERM, then its exit code (-1 if it did not exit normally).
  int terminate() {
    ::kill(pid_, SIGTERM);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  std::string log() const {
    std::ifstream in(log_);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  const fs::path& socket() const { return socket_; }

 private:
  fs::path socket_;
  fs::path log_;
  pid_t pid_ = -1;
};

TEST(ArmlabdRun, ArmlabctlDrivesTheRunningCellAndSigtermStopsItCleanly) {
  const fs::path dir = fs::temp_directory_path() / ("armlab_run_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  Daemon daemon(dir);
  ASSERT_TRUE(daemon.wait_ready(60)) << daemon.log();

  const CommandRun status = daemon.ctl("status");
  EXPECT_NE(status.output.find("realtime at 200 Hz, servos on /dev/pts/"), std::string::npos) << status.output;
  EXPECT_NE(status.output.find("safety     idle"), std::string::npos) << status.output;

  // A move to a named pose, through the control loop, to the end.
  const CommandRun home = daemon.ctl("pose home");
  EXPECT_EQ(home.exit_code, 0) << home.output;
  EXPECT_TRUE(daemon.wait_status("moving -> idle: move finished", 20)) << daemon.ctl("status").output;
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
  EXPECT_NE(daemon.log().find("stopping: the arm brakes to rest"), std::string::npos) << daemon.log();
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
  const CommandRun second = run_command(std::string(ARMLABD_PATH) + " run --no-realtime --socket " + first.socket().string());
  EXPECT_EQ(second.exit_code, 1) << second.output;
  EXPECT_NE(second.output.find("another armlabd is running there"), std::string::npos) << second.output;
  EXPECT_EQ(first.ctl("status").exit_code, 0) << "the first one is untouched";
  EXPECT_EQ(first.terminate(), 0);
  fs::remove_all(dir);
}

}  // namespace
