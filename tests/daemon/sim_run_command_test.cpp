// `armlabd sim run` as people run it: exit code, the score table, the JSON and the image sequence
// it writes, SIGTERM, bad input.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "armlab/camera/replay_source.hpp"
#include "support/command.hpp"
#include "support/property.hpp"

namespace armlab::daemon {
namespace {

namespace fs = std::filesystem;

using testing::CommandRun;

CommandRun armlabd(const std::string& args) {
  return testing::run_command(std::string(ARMLABD_PATH) + " " + args);
}

// The last line of <dir>/results.jsonl.
nlohmann::json last_record(const fs::path& dir) {
  std::ifstream in(dir / "results.jsonl");
  std::string line, last;
  while (std::getline(in, line)) last = line;
  return last.empty() ? nlohmann::json() : nlohmann::json::parse(last);
}

fs::path fresh_dir(const std::string& name) {
  fs::path dir =
      fs::temp_directory_path() / ("armlab_sim_run_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

TEST(SimRunCommand, StacksThePickNStackSceneScoresItAndWritesTheJsonAndFrames) {
  const fs::path dir = fresh_dir("stack");
  const CommandRun r =
      armlabd("sim run --scene pick_n_stack --seed 2 --frames " + (dir / "frames").string() +
              " --frame-period '2 s' --json " + (dir / "score.json").string() + " --state " +
              (dir / "state").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("lockstep at 200 Hz"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("camera calibrated from 4 AprilTags"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("stacked 3 blocks"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("event succeeded"), std::string::npos) << r.output;

  std::ifstream in(dir / "score.json");
  const nlohmann::json score = nlohmann::json::parse(in);
  EXPECT_EQ(score.at("event"), "pick_n_stack");
  EXPECT_TRUE(score.at("success").get<bool>());

  // One frame every 2 s of the run, played back by the replay source in order.
  camera::ReplaySource replay(dir / "frames");
  EXPECT_GE(replay.frame_count(), 10u) << "a stack takes over 20 s";
  camera::Frame frame;
  ASSERT_EQ(replay.grab(TimePoint{0}, frame), camera::GrabResult::kFrame) << replay.last_error();
  EXPECT_EQ(frame.color_bgr.cols, 640);

  // The run's record: every step with its times, the world model at the end, the score.
  const nlohmann::json record = last_record(dir / "state");
  ASSERT_TRUE(record.is_object()) << "no record in " << (dir / "state").string();
  EXPECT_EQ(record.at("scene"), "pick_n_stack");
  EXPECT_EQ(record.at("seed"), 2);
  EXPECT_EQ(record.at("mode"), "lockstep");
  EXPECT_EQ(record.at("outcome"), "done");
  EXPECT_TRUE(record.at("score").at("success").get<bool>());
  const auto& steps = record.at("steps");
  ASSERT_GE(steps.size(), 20u) << "3 picks and places of 9 legs each";
  double previous_end = 0.0;
  for (const auto& step : steps) {
    EXPECT_GE(step.at("start_s").get<double>(), previous_end - 1e-9) << step.dump();
    EXPECT_GE(step.at("end_s").get<double>(), step.at("start_s").get<double>()) << step.dump();
    previous_end = step.at("end_s").get<double>();
  }
  EXPECT_NEAR(previous_end, record.at("sim_time_s").get<double>(), 1e-9);
  EXPECT_TRUE(record.at("retries").is_array());
  std::size_t on_top = 0;  // the stack's top block, seen at level 3
  for (const auto& b : record.at("world")) on_top += b.at("level") == 3 ? 1 : 0;
  EXPECT_EQ(on_top, 1u) << record.at("world").dump();
  fs::remove_all(dir);
}

// To the sky's stack behind the arm (0, -150 mm): the arm grasps straight down on up to the
// seventh block's top (the hover above it tilted), and with the fingers level it would reach 13.
// The run then stacks 7 and says so.
TEST(SimRunCommand, ToTheSkySaysTheArmsLimitAtItsSpotAndStacksToIt) {
  const fs::path dir = fresh_dir("sky");
  const CommandRun r = armlabd("sim run --task to_the_sky --seed 199003 --state " + dir.string());
  EXPECT_NE(r.output.find("the arm reaches 7 blocks high at (0, -150, 0) mm straight down (its "
                          "limit there: 13 with the fingers level"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("stacked 7 blocks"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("7 blocks standing"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

// Line 'em up level 2, seed 206014: the red large block is under a stack of three. Once the
// unstacking has uncovered it the arm looks again from the look pose, so the line starts with it
// (without that look, orange took slot 1 and red stayed where it was).
TEST(SimRunCommand, AfterTheUnstackingTheArmLooksAgainAndTheLinePlansWithWhatItUncovered) {
  const fs::path dir = fresh_dir("unstack");
  const CommandRun r =
      armlabd("sim run --task line_em_up --level 2 --seed 206014 --state " + dir.string());
  const std::size_t unstacked = r.output.find("unstack the ");
  ASSERT_NE(unstacked, std::string::npos) << r.output;
  const std::size_t looked = r.output.find("to the look pose, to see the rest", unstacked);
  const std::size_t red = r.output.find("the red large block at ", unstacked);
  ASSERT_NE(looked, std::string::npos) << r.output;
  ASSERT_NE(red, std::string::npos) << r.output;
  EXPECT_LT(looked, red);
  EXPECT_NE(r.output.find("mm to slot 1", red), std::string::npos) << r.output;
  EXPECT_LT(r.output.find("mm to slot 1", red), r.output.find('\n', red));
  EXPECT_NE(r.output.find("large line  6 blocks, all on the board, rainbow order"),
            std::string::npos)
      << r.output;
  fs::remove_all(dir);
}

// Seed 240004 starts with four large blocks in one stack: the red under the blue is seen on
// another block only from the look after the blue went, and is unstacked then, not left to the
// lines (which skip a block on another).
TEST(SimRunCommand, TheUnstackingGoesOnWithWhatItsLastLookFindsStillOnABlock) {
  const fs::path dir = fresh_dir("unstack_more");
  const CommandRun r =
      armlabd("sim run --task line_em_up --level 2 --seed 240004 --state " + dir.string());
  const std::size_t step = r.output.find("step 2: 2: unstack");
  const std::size_t looked = r.output.find("to the look pose, to see the rest", step);
  const std::size_t red = r.output.find("unstack the red large block at ", step);
  const std::size_t lines = r.output.find("step 3: 3: line up");
  ASSERT_NE(step, std::string::npos) << r.output;
  ASSERT_NE(red, std::string::npos) << r.output;
  ASSERT_NE(lines, std::string::npos) << r.output;
  EXPECT_LT(looked, red) << r.output;
  EXPECT_LT(red, lines) << r.output;
  EXPECT_EQ(r.output.find("(unstack first)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("large line  6 blocks, all on the board, rainbow order"),
            std::string::npos)
      << r.output;
  fs::remove_all(dir);
}

TEST(SimRunCommand, SigtermStopsTheRealtimeTaskAndStillScores) {
  const fs::path dir = fresh_dir("term");
  fs::create_directories(dir);
  const std::string log = (dir / "out.txt").string();
  // Started, then stopped once it has begun the first pick (at most 60 s of waiting for that).
  const std::string script =
      std::string(ARMLABD_PATH) + " sim run --realtime --telemetry " + dir.string() + " --state " +
      dir.string() + " > " + log +
      " 2>&1 & pid=$!; for i in $(seq 600); do grep -q \"going down to the block\" " + log +
      " && break; sleep 0.1; done; kill -TERM $pid; wait $pid; code=$?; cat " + log +
      "; exit $code";
  const CommandRun r = testing::run_command("sh -c '" + script + "'");
  const nlohmann::json record = last_record(dir);
  fs::remove_all(dir);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  // A stopped run still leaves its record.
  ASSERT_TRUE(record.is_object()) << r.output;
  EXPECT_EQ(record.at("outcome"), "stopped") << record.dump();
  EXPECT_EQ(record.at("mode"), "realtime");
  EXPECT_NE(r.output.find("interrupted: the arm brakes to rest and holds"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("task FAILED: interrupted: block 1 of 3"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("stack on tag 1"), std::string::npos) << "the score is still printed\n"
                                                                << r.output;
  EXPECT_NE(r.output.find("summary: task FAILED"), std::string::npos)
      << "and the summary, through a pipe\n"
      << r.output;
}

TEST(SimRunCommand, BadInputIsAUsageErrorOrNamesTheMissingScene) {
  const CommandRun limit = armlabd("sim run --time-limit 'ten seconds'");
  EXPECT_EQ(limit.exit_code, 64) << limit.output;
  EXPECT_NE(limit.output.find("--time-limit"), std::string::npos) << limit.output;
  const CommandRun scene = armlabd("sim run --scene no_such_scene");
  EXPECT_EQ(scene.exit_code, 1) << scene.output;
  EXPECT_NE(scene.output.find("no scene 'no_such_scene'"), std::string::npos) << scene.output;
}

}  // namespace
}  // namespace armlab::daemon
