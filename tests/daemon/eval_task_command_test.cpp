// `armlabd eval task` as people run it: the runs it makes, its summary and JSON, and the task
// files it refuses.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "support/command.hpp"

namespace armlab::daemon {
namespace {

using testing::CommandRun;

CommandRun armlabd(const std::string& args) {
  return testing::run_command(std::string(ARMLABD_PATH) + " " + args);
}

TEST(EvalTaskCommand, RunsTheSeedsInTurnAndCountsWhatScoredWithinTheLabsLimit) {
  const CommandRun r = armlabd("eval task --scenes 2 --seed 3 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json out = nlohmann::json::parse(r.output);
  EXPECT_EQ(out["scene"], "pick_n_stack");
  EXPECT_EQ(out["level"], 1);
  EXPECT_EQ(out["scenes"], 2);
  EXPECT_EQ(out["time_limit_s"], 120.0);
  ASSERT_EQ(out["per_run"].size(), 2u);
  int scored = 0;
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& run = out["per_run"][i];
    EXPECT_EQ(run["seed"], 3 + i);
    EXPECT_GT(run["sim_time_s"].get<double>(), 5.0);
    EXPECT_LE(run["sim_time_s"].get<double>(), 120.0 + 1.0);
    // Seeds 3 and 4 stack in full (each one stack of three).
    EXPECT_TRUE(run["scored"].get<bool>()) << run.dump();
    EXPECT_EQ(run["points"], run["max_points"]) << run.dump();
    scored += run["scored"].get<bool>() ? 1 : 0;
  }
  EXPECT_EQ(out["succeeded"], scored);
  EXPECT_EQ(out["success_rate"], scored / 2.0);
  EXPECT_TRUE(out["failures"].empty()) << out.dump();
  // Of two runs, the median is their mean and the max the longer.
  const double a = out["per_run"][0]["sim_time_s"].get<double>();
  const double b = out["per_run"][1]["sim_time_s"].get<double>();
  EXPECT_NEAR(out["time_s"]["median"].get<double>(), (a + b) / 2, 1e-9);
  EXPECT_EQ(out["time_s"]["max"].get<double>(), std::max(a, b));
  const double pa = out["per_run"][0]["points"].get<double>();
  const double pb = out["per_run"][1]["points"].get<double>();
  EXPECT_EQ(out["points"]["mean"].get<double>(), (pa + pb) / 2);
  EXPECT_EQ(out["points"]["min"].get<double>(), std::min(pa, pb));
  EXPECT_EQ(out["points"]["max"].get<double>(), std::max(pa, pb));
  // Each stack of three: the first two blocks seen where they came to rest before the next went
  // on, each within the stack's tolerance of its aim; the median and p90 of the four.
  std::vector<double> landings;
  for (std::size_t i = 0; i < 2; ++i) {
    for (const auto& m : out["per_run"][i]["landing_misses_mm"])
      landings.push_back(m.get<double>());
  }
  ASSERT_EQ(landings.size(), 4u);
  EXPECT_EQ(out["landing_miss_mm"]["blocks"], 4);
  std::sort(landings.begin(), landings.end());
  for (const double m : landings) EXPECT_LT(m, 10.0);
  EXPECT_NEAR(out["landing_miss_mm"]["median"].get<double>(), (landings[1] + landings[2]) / 2,
              1e-9);
  EXPECT_GE(out["landing_miss_mm"]["p90"].get<double>(),
            out["landing_miss_mm"]["median"].get<double>());
}

// Two jobs run the seeds on two threads; each run is its own lockstep cell, so the rows are the
// ones one job gives, in seed order.
TEST(EvalTaskCommand, TwoJobsGiveTheRowsOneJobGives) {
  const CommandRun one = armlabd("eval task --scenes 3 --seed 11 --json --jobs 1");
  const CommandRun two = armlabd("eval task --scenes 3 --seed 11 --json --jobs 2");
  ASSERT_EQ(one.exit_code, 0) << one.output;
  ASSERT_EQ(two.exit_code, 0) << two.output;
  const nlohmann::json a = nlohmann::json::parse(one.output);
  const nlohmann::json b = nlohmann::json::parse(two.output);
  ASSERT_EQ(a["per_run"].size(), 3u);
  EXPECT_EQ(a["per_run"], b["per_run"]);
  EXPECT_EQ(a["succeeded"], b["succeeded"]);
}

// The task named first, its scene found by event and level; a level no scene has says which do.
TEST(EvalTaskCommand, ATaskAndALevelRunTheScenesOfThatEventAndLevel) {
  const CommandRun r = armlabd("eval task pick_n_sort --level 1 --scenes 1 --seed 5 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json out = nlohmann::json::parse(r.output);
  EXPECT_EQ(out["task"], "pick_n_sort");
  EXPECT_EQ(out["scene"], "pick_n_sort_level1");
  EXPECT_EQ(out["level"], 1);

  // Two pick 'n stack scenes are level 1 (the accuracy scene too): the one named for the event.
  const CommandRun own = armlabd("eval task --level 1 --scenes 1 --seed 3 --json");
  ASSERT_EQ(own.exit_code, 0) << own.output;
  EXPECT_EQ(nlohmann::json::parse(own.output)["scene"], "pick_n_stack");

  const CommandRun none = armlabd("eval task to_the_sky --level 3 --scenes 1");
  EXPECT_NE(none.exit_code, 0) << none.output;
  EXPECT_NE(none.output.find("no scene in"), std::string::npos) << none.output;
  EXPECT_NE(none.output.find("to_the_sky level 3 (its levels there: 1)"), std::string::npos)
      << none.output;
  EXPECT_EQ(none.output.find("seed"), std::string::npos) << none.output;  // no run started

  const CommandRun mismatch = armlabd("eval task --scene line_em_up --level 1 --scenes 1");
  EXPECT_NE(mismatch.exit_code, 0) << mismatch.output;
  EXPECT_NE(mismatch.output.find("scene line_em_up is line_em_up level 2, not level 1"),
            std::string::npos)
      << mismatch.output;
}

TEST(EvalTaskCommand, AWrongTaskFileIsRefusedWithItsLineAndColumnBeforeAnyRun) {
  const std::filesystem::path file = std::filesystem::temp_directory_path() /
                                     ("eval_task_wrong_" + std::to_string(::getpid()) + ".yaml");
  {
    std::ofstream out(file);
    out << "name: wrong\nsteps:\n  - move: home\n  - sort: {by: size, from: front, small: "
           "sort_smal, large: sort_large}\n";
  }
  const CommandRun r = armlabd("eval task --scene pick_n_sort --scenes 1 " + file.string());
  std::filesystem::remove(file);
  EXPECT_EQ(r.exit_code, 65) << r.output;
  EXPECT_NE(r.output.find(file.string() + ":4:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("sort_small"), std::string::npos) << r.output;  // did you mean
  EXPECT_EQ(r.output.find("seed"), std::string::npos) << r.output;        // no run started
}

}  // namespace
}  // namespace armlab::daemon
