// `armlabd run --config DIR` on the hardware body, end to end: the real serial driver on a real
// tty (the pty that `armlabd sim servos` serves its seven emulated X430s on, the arm as the U2D2
// shows it), the camera a replay of recorded snapshots, the body assembled by the same control
// stack as the simulated cell. It must tell systemd it is ready, answer armlabctl, move to home
// and sleep, and stop on SIGTERM with exit 0. Then the same config with `cell: sim`.

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <cstdlib>
#include <fstream>

#include "daemon_process.hpp"
#include "support/property.hpp"
#include "support/sanitized.hpp"

namespace {

namespace fs = std::filesystem;
using armlab::testing::ChildProcess;
using armlab::testing::CommandRun;
using armlab::testing::Daemon;
using armlab::testing::TempDir;

// A socket standing in for systemd's: the daemon's sd_notify messages arrive here.
class NotifySocket {
 public:
  explicit NotifySocket(const fs::path& path) : path_(path) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
    bound_ = ::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
    ::setenv("NOTIFY_SOCKET", path.c_str(), 1);  // for the daemon spawned next
  }
  ~NotifySocket() {
    ::unsetenv("NOTIFY_SOCKET");
    ::close(fd_);
  }
  bool bound() const { return bound_; }
  // Every message received so far, one after another.
  std::string received() {
    char buf[4096];
    for (ssize_t n; (n = ::recv(fd_, buf, sizeof buf, 0)) > 0;)
      messages_.append(buf, n).append("\n");
    return messages_;
  }

 private:
  fs::path path_;
  int fd_ = -1;
  bool bound_ = false;
  std::string messages_;
};

void write_file(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

// A config folder of the shipped robot, camera and board files and an armlabd.yaml of our own.
fs::path config_with(const fs::path& dir, const std::string& armlabd_yaml) {
  fs::path config = dir / "config";
  fs::create_directories(config);
  const fs::path shipped = armlab::testing::source_path("config");
  for (const char* f : {"rx200.yaml", "camera.yaml", "board.yaml"})
    fs::copy_file(shipped / f, config / f);
  fs::copy(shipped / "sim", config / "sim", fs::copy_options::recursive);
  write_file(config / "armlabd.yaml", armlabd_yaml);
  return config;
}

// The daemon's control rate: the shipped 200 Hz; 100 Hz under a sanitizer, whose daemon holds
// about that and, overrunning a 200 Hz loop, sends goals late enough to drive the shoulder past
// its velocity limit (docs/sanitizers.md).
const std::string kRate = armlab::testing::kSanitized ? "100 Hz" : "200 Hz";
const std::string kControl = armlab::testing::kSanitized ? "control:\n  rate: 100 Hz\n" : "";

// Drives a started daemon through what a person does first: status, home, sleep, a snapshot.
void home_and_sleep(Daemon& daemon, const std::string& body, const fs::path& dir) {
  const CommandRun status = daemon.ctl("status");
  EXPECT_EQ(status.exit_code, 0) << status.output;
  EXPECT_NE(status.output.find(body), std::string::npos) << status.output;
  EXPECT_NE(status.output.find("safety     idle"), std::string::npos) << status.output;
  for (const char* pose : {"home", "sleep"}) {
    const CommandRun move = daemon.ctl(std::string("pose ") + pose);
    EXPECT_EQ(move.exit_code, 0) << move.output;
    EXPECT_TRUE(daemon.wait_status("moving -> idle: move finished", 20))
        << pose << "\n"
        << daemon.ctl("status").output;
    EXPECT_TRUE(daemon.wait_status("safety     idle", 5)) << daemon.ctl("status").output;
  }
  const CommandRun snap = daemon.ctl("snapshot " + (dir / "snap").string());
  EXPECT_EQ(snap.exit_code, 0) << snap.output;
  EXPECT_TRUE(fs::exists(dir / "snap" / "color.png")) << snap.output;
}

TEST(ArmlabdRunHardware, TheHardwareBodyOnAServoPtyWithAReplayCameraStartsMovesAndStops) {
  TempDir dir("armlab_run_hw");
  // The arm's servos, as the U2D2 would show them: a tty with seven X430s on it.
  ChildProcess servos(
      {ARMLABD_PATH, "sim", "servos", "--config", armlab::testing::source_path("config")});
  const std::string port = servos.line();
  ASSERT_EQ(port.rfind("/dev/pts/", 0), 0u) << "sim servos printed " << port;
  // The camera: two recorded snapshots, played back in a loop.
  for (const char* name : {"snap_000", "snap_001"}) {
    const CommandRun snap = armlab::testing::run_command(
        std::string(ARMLABD_PATH) + " sim snapshot --scene pick_n_stack --no-noise --out " +
        (dir.path / "replay" / name).string());
    ASSERT_EQ(snap.exit_code, 0) << snap.output;
  }
  const fs::path config =
      config_with(dir.path,
                  "cell: hardware\n"
                  "hardware:\n"
                  "  port: " +
                      port +
                      "\n"
                      "  reply_margin: 8 ms  # the emulator is a thread on a busy machine\n"
                      "  camera:\n"
                      "    source: replay\n"
                      "    dir: " +
                      (dir.path / "replay").string() +
                      "\n"
                      "    frame_rate: 10 Hz\n" +
                      kControl);

  NotifySocket notify(dir.path / "notify.sock");
  ASSERT_TRUE(notify.bound());
  Daemon daemon(dir.path, {"--config", config.string()});
  ASSERT_TRUE(daemon.wait_ready(60)) << daemon.log();
  EXPECT_NE(notify.received().find("READY=1"), std::string::npos) << notify.received();
  EXPECT_NE(notify.received().find("hardware at " + kRate + ", servos on " + port),
            std::string::npos)
      << notify.received();

  home_and_sleep(daemon, "hardware at " + kRate + ", servos on " + port, dir.path);
  // A task through the socket, to its end: it calibrates from the replayed tags, then moves.
  // (The replay's blocks never move, so this task leaves them be.) No truth: no score.
  write_file(dir.path / "visit.yaml",
             "name: visit\nsteps:\n  - move: home\n  - gripper: open\n  - wait: 300 ms\n"
             "  - move: sleep\n");
  const CommandRun run = daemon.ctl("task run " + (dir.path / "visit.yaml").string());
  EXPECT_EQ(run.exit_code, 0) << run.output;
  bool ended = false;
  for (int i = 0; i < 600 && !ended; ++i) {
    ended = daemon.ctl("task status").output.find("result     done") != std::string::npos;
    if (!ended) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  const CommandRun task = daemon.ctl("--json task status");
  EXPECT_TRUE(ended) << task.output << daemon.log();
  EXPECT_NE(task.output.find("\"steps_begun\": 4"), std::string::npos) << task.output;
  EXPECT_NE(task.output.find("\"score\": null"), std::string::npos) << task.output;
  EXPECT_NE(daemon.log().find("camera calibrated from"), std::string::npos) << daemon.log();
  // No truth on the real arm: the blocks are refused, saying why.
  const CommandRun blocks = daemon.ctl("blocks");
  EXPECT_EQ(blocks.exit_code, 1) << blocks.output;
  EXPECT_NE(blocks.output.find("no ground truth"), std::string::npos) << blocks.output;

  EXPECT_EQ(daemon.terminate(), 0) << daemon.log();
  EXPECT_NE(daemon.log().find("the real arm on " + port), std::string::npos) << daemon.log();
  EXPECT_NE(daemon.log().find("at the sleep pose"), std::string::npos) << daemon.log();
  EXPECT_NE(notify.received().find("STOPPING=1"), std::string::npos) << notify.received();
  EXPECT_FALSE(fs::exists(daemon.socket()));
  EXPECT_EQ(servos.stop(SIGTERM), 0) << "the servos outlive the daemon that drove them";
}

TEST(ArmlabdRunHardware, TheSameConfigWithCellSimRunsTheSimulatedCell) {
  TempDir dir("armlab_run_sim");
  const fs::path config = config_with(dir.path,
                                      "cell: sim\n"
                                      "sim:\n"
                                      "  scene: pick_n_stack\n"
                                      "hardware:\n"
                                      "  port: /dev/ttyDXL\n"
                                      "  camera:\n"
                                      "    source: replay\n"
                                      "    dir: replay\n" +
                                          kControl);
  NotifySocket notify(dir.path / "notify.sock");
  Daemon daemon(dir.path, {"--config", config.string()});
  ASSERT_TRUE(daemon.wait_ready(60)) << daemon.log();
  EXPECT_NE(notify.received().find("READY=1"), std::string::npos) << notify.received();
  home_and_sleep(daemon, "realtime at " + kRate + ", servos on /dev/pts/", dir.path);
  EXPECT_TRUE(fs::exists(dir.path / "snap" / "truth.json"))
      << "the simulator's snapshot has its truth";
  EXPECT_EQ(daemon.terminate(), 0) << daemon.log();
  EXPECT_NE(daemon.log().find("at the sleep pose"), std::string::npos) << daemon.log();
}

TEST(ArmlabdRunHardware, AHardwareCellWithoutItsPortOrWithARealsenseCameraIsAConfigError) {
  TempDir dir("armlab_run_hwbad");
  const fs::path config = config_with(dir.path,
                                      "cell: hardware\n"
                                      "hardware:\n"
                                      "  port: /dev/null\n"
                                      "  camera:\n"
                                      "    source: realsense\n");
  const CommandRun realsense =
      armlab::testing::run_command(std::string(ARMLABD_PATH) + " run --no-realtime --config " +
                                   config.string() + " --socket " + (dir.path / "s.sock").string());
#ifdef ARMLAB_HAVE_REALSENSE
  // Built with librealsense2, on a machine with no camera: refused before the arm is touched.
  EXPECT_NE(realsense.exit_code, 0) << realsense.output;
  EXPECT_NE(realsense.output.find("no RealSense camera found"), std::string::npos)
      << realsense.output;
#else
  // Built without it: a config error saying how to get it.
  EXPECT_EQ(realsense.exit_code, 78) << realsense.output;
  EXPECT_NE(realsense.output.find("hardware.camera.source"), std::string::npos) << realsense.output;
  EXPECT_NE(realsense.output.find("install librealsense2"), std::string::npos) << "what to do\n"
                                                                               << realsense.output;
#endif
  write_file(config / "armlabd.yaml",
             "cell: hardware\nhardware:\n  camera:\n    source: replay\n    dir: x\n");
  const CommandRun no_port = armlab::testing::run_command(
      std::string(ARMLABD_PATH) + " run --no-realtime --config " + config.string());
  EXPECT_EQ(no_port.exit_code, 78) << no_port.output;
  EXPECT_NE(no_port.output.find("armlabd.yaml:3:"), std::string::npos) << no_port.output;
  EXPECT_NE(no_port.output.find("port"), std::string::npos) << no_port.output;
}

}  // namespace
