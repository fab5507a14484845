// Teach and repeat through the socket (issue 15), in the simulated cell: from the sleep pose the
// joints go limp, a hand (the simulator's stand-in for a person) moves the arm, each pose is
// recorded with what the fingers do there, the recording is saved as a task that replays it, and
// the task runs it.

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "armlab/kinematics/inverse.hpp"
#include "armlab/planner/pick_place.hpp"
#include "daemon_process.hpp"
#include "support/property.hpp"

namespace {

namespace fs = std::filesystem;
using armlab::Vec3;
using armlab::kinematics::JointArray;
using armlab::testing::Daemon;
using armlab::testing::SocketClient;
using armlab::testing::TempDir;
using nlohmann::json;

json ask(const Daemon& daemon, const json& request, double seconds = 10.0) {
  SocketClient c(daemon.socket());
  const auto reply = c.ask(request.dump(), seconds);
  return reply ? json::parse(*reply, nullptr, false) : json();
}

// Straight down over a block of side 38 mm centred at (x, y) on the board, the tool `above_m` over
// the grasp point (a little above the block's centre).
JointArray over(const armlab::kinematics::RobotModel& robot, double x, double y, double above_m) {
  const Vec3 world(x, y, 0.019 + 0.005 + above_m);
  const Vec3 base = robot.T_world_base.inverse() * world;
  armlab::kinematics::IkTarget target;
  target.position_m = base;
  target.psi_rad = armlab::kPi / 2;
  target.wrist_rotate_rad = armlab::planner::wrist_rotate_for_yaw(robot, base, 0.0);
  const auto solutions = armlab::kinematics::solve_ik(robot, target);
  const auto chosen = armlab::kinematics::choose_solution(robot, target, solutions, robot.home_rad);
  EXPECT_TRUE(chosen) << chosen.error().message;
  return chosen ? chosen->q_rad : robot.home_rad;
}

// The hand takes the arm to `q`; true once the measured joints are within half a degree of it.
bool guide(const Daemon& daemon, const JointArray& q) {
  json joints = json::array();
  for (double v : q) joints.push_back(v);
  const json moved = ask(daemon, {{"command", "sim_hand"}, {"joints", joints}});
  EXPECT_TRUE(moved.value("ok", false)) << moved;
  const char* names[] = {"waist", "shoulder", "elbow", "wrist_angle", "wrist_rotate"};
  for (int i = 0; i < 200; ++i) {
    const json s = ask(daemon, {{"command", "status"}});
    bool there = true;
    for (std::size_t j = 0; j < q.size(); ++j) {
      const double deg = s["joints_deg"].value(names[j], 1e9);
      there = there && std::abs(deg - armlab::rad_to_deg(q[j])) < 0.5;
    }
    if (there) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

void record(const Daemon& daemon, const JointArray& q, const char* gripper = nullptr) {
  ASSERT_TRUE(guide(daemon, q)) << ask(daemon, {{"command", "status"}});
  json r = {{"command", "teach_record"}};
  if (gripper) r["gripper"] = gripper;
  const json kept = ask(daemon, r);
  ASSERT_TRUE(kept.value("ok", false)) << kept;
  if (gripper) std::this_thread::sleep_for(std::chrono::milliseconds(800));  // the fingers
}

// armlabctl `args` is refused by the daemon (exit 1), saying `why`.
void expect_refused(const Daemon& daemon, const std::string& args, const std::string& why) {
  const auto r = daemon.ctl(args);
  EXPECT_EQ(r.exit_code, 1) << args << ": " << r.output;
  EXPECT_NE(r.output.find(why), std::string::npos) << args << ": " << r.output;
}

TEST(ArmlabdTeach, ACycleTaughtByHandIsSavedAsATaskAndReplayedThreeTimes) {
  TempDir dir("armlab_teach");
  const fs::path config = armlab::testing::source_path("config");
  const auto robot = armlab::kinematics::load_robot_model(config / "rx200.yaml");
  Daemon daemon(dir.path, armlab::testing::paced_config(dir.path));
  ASSERT_TRUE(daemon.wait_ready(60)) << daemon.log();

  // Only from the sleep pose, and the warning is armlabctl's to give.
  const auto unconfirmed = daemon.ctl("teach start < /dev/null");
  EXPECT_EQ(unconfirmed.exit_code, 64) << unconfirmed.output;
  EXPECT_NE(unconfirmed.output.find("joints go limp"), std::string::npos) << unconfirmed.output;
  ASSERT_EQ(daemon.ctl("pose home").exit_code, 0);
  ASSERT_TRUE(daemon.wait_status("moving -> idle: move finished", 20));
  expect_refused(daemon, "teach start --yes", "not at its sleep pose");
  // No hand on an arm the servos drive.
  expect_refused(daemon, "sim-hand 0 0 0 0 0", "teach start first");
  ASSERT_EQ(daemon.ctl("pose sleep").exit_code, 0);
  ASSERT_TRUE(daemon.wait_status("moving -> idle: move finished", 20));
  const auto start = daemon.ctl("teach start --yes");
  ASSERT_EQ(start.exit_code, 0) << start.output;
  EXPECT_NE(daemon.ctl("status").output.find("safety     disabled"), std::string::npos);

  // By hand: up to home, over a spot on the board (the fingers close there), over another (they
  // open), home again.
  record(daemon, robot.home_rad);
  record(daemon, over(robot, -0.15, 0.2, 0.05), "close");
  record(daemon, over(robot, 0.15, 0.2, 0.05), "open");
  record(daemon, robot.home_rad);
  const auto saved = daemon.ctl("teach save cycle --times 3");
  ASSERT_EQ(saved.exit_code, 0) << saved.output;
  EXPECT_NE(saved.output.find("4 waypoints"), std::string::npos) << saved.output;
  ASSERT_EQ(daemon.ctl("teach stop").exit_code, 0);
  EXPECT_TRUE(daemon.wait_status("safety     idle", 5)) << daemon.ctl("status").output;
  const fs::path task = dir.path / "runs" / "taught" / "cycle.yaml";
  const fs::path waypoints = dir.path / "runs" / "taught" / "cycle.waypoints.yaml";
  ASSERT_TRUE(fs::exists(task)) << saved.output;
  ASSERT_TRUE(fs::exists(waypoints)) << saved.output;
  EXPECT_EQ(daemon.ctl("--json task status").exit_code, 0);

  // The taught task: the replay, 3 times over, each pass through every waypoint.
  ASSERT_EQ(daemon.ctl("task run " + task.string()).exit_code, 0);
  json t;
  for (int i = 0; i < 240; ++i) {
    t = ask(daemon, {{"command", "task_status"}});
    if (!t.value("running", true)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  ASSERT_EQ(t.value("state", ""), "done") << t << daemon.log();
  EXPECT_EQ(t.value("steps_begun", 0), 3) << t;
  std::size_t legs = 0;
  for (const auto& line : t["lines"]) legs += line.value("what", "").rfind("waypoints ", 0) == 0;
  EXPECT_EQ(legs, 9u) << t;  // three legs a pass: to the close, to the open, home
  const json s = ask(daemon, {{"command", "status"}});
  const char* names[] = {"waist", "shoulder", "elbow", "wrist_angle", "wrist_rotate"};
  for (std::size_t j = 0; j < 5; ++j) {
    EXPECT_NEAR(s["joints_deg"].value(names[j], 1e9), armlab::rad_to_deg(robot.home_rad[j]), 3.0)
        << names[j];
  }
  EXPECT_EQ(daemon.terminate(), 0) << daemon.log();
}

}  // namespace
