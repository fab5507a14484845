// `armlabd eval task` as people run it: the runs it makes, its summary and JSON, and the task
// files it refuses.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "support/command.hpp"

namespace armlab::daemon {
namespace {

using testing::CommandRun;

CommandRun armlabd(const std::string& args) {
  return testing::run_command(std::string(ARMLABD_PATH) + " " + args);
}

TEST(EvalTaskCommand, RunsTheSeedsInTurnAndCountsWhatScoredWithinTheLabsLimit) {
  const CommandRun r = armlabd("eval task --runs 2 --seed 3 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json out = nlohmann::json::parse(r.output);
  EXPECT_EQ(out["scene"], "pick_n_stack");
  EXPECT_EQ(out["runs"], 2);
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
  EXPECT_EQ(out["scored"], scored);
  // Of two runs, the median is their mean and the max the longer.
  const double a = out["per_run"][0]["sim_time_s"].get<double>();
  const double b = out["per_run"][1]["sim_time_s"].get<double>();
  EXPECT_NEAR(out["sim_time_s"]["median"].get<double>(), (a + b) / 2, 1e-9);
  EXPECT_EQ(out["sim_time_s"]["max"].get<double>(), std::max(a, b));
}

TEST(EvalTaskCommand, AWrongTaskFileIsRefusedWithItsLineAndColumnBeforeAnyRun) {
  const std::filesystem::path file = std::filesystem::temp_directory_path() /
                                     ("eval_task_wrong_" + std::to_string(::getpid()) + ".yaml");
  {
    std::ofstream out(file);
    out << "name: wrong\nsteps:\n  - move: home\n  - sort: {by: size, from: front, small: "
           "sort_smal, large: sort_large}\n";
  }
  const CommandRun r = armlabd("eval task --scene pick_n_sort --runs 1 --task " + file.string());
  std::filesystem::remove(file);
  EXPECT_EQ(r.exit_code, 65) << r.output;
  EXPECT_NE(r.output.find(file.string() + ":4:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("sort_small"), std::string::npos) << r.output;  // did you mean
  EXPECT_EQ(r.output.find("seed"), std::string::npos) << r.output;        // no run started
}

}  // namespace
}  // namespace armlab::daemon
