// Teach and repeat through the socket (issue 15), in the simulated cell: from the sleep pose the
// joints go limp, a hand (the simulator's stand-in for a person) moves the arm, each pose is
// recorded with what the fingers do there, the recording is saved as a task that replays it, and
// the task runs it.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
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

// Two blocks on the board, each with a spot to go to (mm): the lab's checkpoint moves both there
// and back, 10 times over.
struct Move {
  const char* colour;
  double from_x, from_y, to_x, to_y;
};
constexpr Move kOut[] = {{"red", -150, 220, -150, 140}, {"blue", 150, 220, 150, 140}};

// The shipped config with the scene of those two blocks, the lamp and camera error of seed 1.
fs::path two_block_config(const fs::path& dir) {
  fs::path config = armlab::testing::copied_config(dir);
  std::ifstream in(config / "sim" / "pick_n_stack.yaml");
  std::string scene((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  scene = scene.substr(0, scene.find("random_blocks:"));
  scene.replace(scene.find("name: pick_n_stack"), 18, "name: two_blocks");
  scene += "blocks:\n";
  for (const Move& m : kOut) {
    scene += "  - {colour: " + std::string(m.colour) + ", size: large, position: [" +
             std::to_string(m.from_x) + " mm, " + std::to_string(m.from_y) + " mm], yaw: 0}\n";
  }
  std::ofstream(config / "sim" / "two_blocks.yaml") << scene;
  std::ifstream yin(config / "armlabd.yaml");
  std::string yaml((std::istreambuf_iterator<char>(yin)), std::istreambuf_iterator<char>());
  yaml.replace(yaml.find("scene: pick_n_stack"), 19, "scene: two_blocks");
  std::ofstream(config / "armlabd.yaml") << yaml;
  armlab::testing::allow_20_missed_replies(config);  // (a long replay)
  return config;
}

// Where each block rests now, by colour (mm on the board); a block off the board is not there.
std::map<std::string, Vec3> resting(const Daemon& daemon) {
  std::map<std::string, Vec3> out;
  const json b = ask(daemon, {{"command", "blocks"}});
  for (const auto& block : b.value("blocks", json::array())) {
    const auto& p = block["position_mm"];
    out[block.value("colour", "")] = Vec3(p[0].get<double>(), p[1].get<double>(), p[2]);
  }
  return out;
}

TEST(ArmlabdTeach, ACycleTaughtByHandMovesTwoBlocksBackAndForthTenTimes) {
  TempDir dir("armlab_teach");
  const fs::path config = two_block_config(dir.path);
  const auto robot = armlab::kinematics::load_robot_model(config / "rx200.yaml");
  Daemon daemon(dir.path, {"--config", config.string()});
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

  // By hand, from home: each block to its spot, then each back, home again. A move: over the
  // block, down (the fingers close), up, over the spot, down (they open), up.
  const double hover = 0.05;
  const auto carry = [&](double fx, double fy, double tx, double ty) {
    record(daemon, over(robot, fx, fy, hover));
    record(daemon, over(robot, fx, fy, 0.0), "close");
    record(daemon, over(robot, fx, fy, hover));
    record(daemon, over(robot, tx, ty, hover));
    record(daemon, over(robot, tx, ty, 0.0), "open");
    record(daemon, over(robot, tx, ty, hover));
  };
  record(daemon, robot.home_rad);
  for (const Move& m : kOut) carry(m.from_x / 1e3, m.from_y / 1e3, m.to_x / 1e3, m.to_y / 1e3);
  for (const Move& m : kOut) carry(m.to_x / 1e3, m.to_y / 1e3, m.from_x / 1e3, m.from_y / 1e3);
  record(daemon, robot.home_rad);
  if (HasFatalFailure()) return;
  // The hand carried them there and back (the hand holds the arm where it is told: no sag).
  for (const Move& m : kOut) {
    const Vec3 p = resting(daemon)[m.colour];
    EXPECT_LT(std::hypot(p.x() - m.from_x, p.y() - m.from_y), 3.0)
        << m.colour << " " << p.transpose();
  }
  const auto saved = daemon.ctl("teach save cycle --times 10");
  ASSERT_EQ(saved.exit_code, 0) << saved.output;
  EXPECT_NE(saved.output.find("26 waypoints"), std::string::npos) << saved.output;
  ASSERT_EQ(daemon.ctl("teach stop").exit_code, 0);
  EXPECT_TRUE(daemon.wait_status("safety     idle", 5)) << daemon.ctl("status").output;
  const fs::path task = dir.path / "runs" / "taught" / "cycle.yaml";
  const fs::path waypoints = dir.path / "runs" / "taught" / "cycle.waypoints.yaml";
  ASSERT_TRUE(fs::exists(task)) << saved.output;
  ASSERT_TRUE(fs::exists(waypoints)) << saved.output;

  // The taught task: the cycle 10 times. Each time a block comes down on the board somewhere new
  // is counted, and where: out to its spot and back is two. The arm replays the joints the hand
  // held, where the servos sag a little under the load, and a block rides a few mm along the pads
  // from one move to the next, so a block lands near its taught spot, not on it: within 35 mm
  // (the spots are 80 mm apart).
  ASSERT_EQ(daemon.ctl("task run " + task.string()).exit_code, 0);
  std::map<std::string, Vec3> last = resting(daemon);
  std::map<std::string, int> arrivals;
  std::map<std::string, double> farthest_mm;
  json t;
  for (int i = 0; i < 2400; ++i) {
    t = ask(daemon, {{"command", "task_status"}});
    for (const Move& m : kOut) {
      const Vec3 p = resting(daemon)[m.colour];
      const bool on_board = std::abs(p.z() - 19.0) < 3.0;
      if (!on_board || (p - last[m.colour]).head<2>().norm() < 40.0) continue;
      const bool out = arrivals[m.colour]++ % 2 == 0;
      const double off_mm = out ? std::hypot(p.x() - m.to_x, p.y() - m.to_y)
                                : std::hypot(p.x() - m.from_x, p.y() - m.from_y);
      farthest_mm[m.colour] = std::max(farthest_mm[m.colour], off_mm);
      last[m.colour] = p;
    }
    if (!t.value("running", true)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  ASSERT_EQ(t.value("state", ""), "done") << t << daemon.log();
  EXPECT_EQ(t.value("steps_begun", 0), 10) << t;
  // The record keeps every line: nine legs a pass, between the eight finger actions and home.
  std::ifstream results(dir.path / "runs" / "results.jsonl");
  std::string last_record;
  for (std::string line; std::getline(results, line);) last_record = line;
  std::size_t legs = 0;
  for (const auto& step : json::parse(last_record, nullptr, false).value("steps", json::array())) {
    legs += step.value("what", "").rfind("waypoints ", 0) == 0;
  }
  EXPECT_EQ(legs, 90u) << last_record;
  for (const Move& m : kOut) {
    EXPECT_EQ(arrivals[m.colour], 20) << m.colour;
    EXPECT_LT(farthest_mm[m.colour], 35.0) << m.colour;
    std::printf("%s: %d arrivals, at most %.1f mm from its taught spot\n", m.colour,
                arrivals[m.colour], farthest_mm[m.colour]);
  }
  const json s = ask(daemon, {{"command", "status"}});
  const char* names[] = {"waist", "shoulder", "elbow", "wrist_angle", "wrist_rotate"};
  for (std::size_t j = 0; j < 5; ++j) {
    EXPECT_NEAR(s["joints_deg"].value(names[j], 1e9), armlab::rad_to_deg(robot.home_rad[j]), 3.0)
        << names[j];
  }
  EXPECT_EQ(daemon.terminate(), 0) << daemon.log();
}

}  // namespace
