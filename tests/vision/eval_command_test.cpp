// `armlabd eval calibration` as people run it: a row per scene and mount, a summary line, and
// usage errors for what it cannot run.

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "support/command.hpp"
#include "support/property.hpp"

namespace armlab::vision {
namespace {
using armlab::testing::CommandRun;

CommandRun run(const std::string& args) {
  return armlab::testing::run_command(std::string(ARMLABD_PATH) + " eval calibration --config " +
                                      armlab::testing::source_path("config") + " " + args);
}

// Rows whose mount column reads `mount` ("scene" or "random").
int count_rows(const std::string& output, const std::string& mount) {
  const std::string column = " " + mount + " ";
  int n = 0;
  for (std::size_t at = output.find(column); at != std::string::npos;
       at = output.find(column, at + 1))
    ++n;
  return n;
}

TEST(EvalCalibrationCommand, QuickCalibratesEverySceneFromItsOwnMount) {
  const CommandRun r = run("--quick");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  for (const char* scene : {"pick_n_stack", "pick_n_stack_accuracy", "pick_n_sort", "line_em_up",
                            "stack_em_high", "to_the_sky"}) {
    EXPECT_NE(r.output.find(scene), std::string::npos) << scene << "\n" << r.output;
  }
  EXPECT_EQ(count_rows(r.output, "random"), 0) << r.output;
  EXPECT_NE(r.output.find("summary: 11 of 11 frames calibrated"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("left out: each tag's centre on the board"), std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("refused"), std::string::npos) << r.output;
}

TEST(EvalCalibrationCommand, SeedsAddRandomMountsToTheChosenScenes) {
  const CommandRun r = run("--scenes pick_n_stack --seeds 2");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(count_rows(r.output, "scene"), 1) << r.output;
  EXPECT_EQ(count_rows(r.output, "random"), 2) << r.output;
  EXPECT_NE(r.output.find("summary: 3 of 3 frames calibrated"), std::string::npos) << r.output;
}

TEST(EvalCalibrationCommand, SeedPicksTheFirstRandomMount) {
  const CommandRun r = run("--scenes pick_n_stack --seeds 2 --seed 31000");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(" 31000 random "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(" 31001 random "), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find(" 31002 random "), std::string::npos) << r.output;
}

// pick_n_sort's own layout puts a block on tag 3: the eval says so, and calibrates on the rest.
TEST(EvalCalibrationCommand, AMissingTagIsReportedWithWhatHidesIt) {
  const CommandRun r = run("--quick --scenes pick_n_sort");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("missing pick_n_sort: tag 3 covered by a block"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("missing tags: 1 frames; covered by a block 1;"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("summary: 1 of 1 frames calibrated"), std::string::npos) << r.output;
}

TEST(EvalCalibrationCommand, AnUnknownSceneOrSolverIsAnErrorNotACrash) {
  const CommandRun scene = run("--quick --scenes no_such_scene");
  EXPECT_NE(scene.exit_code, 0);
  EXPECT_NE(scene.output.find("no_such_scene"), std::string::npos) << scene.output;
  const CommandRun solver = run("--quick --solver dlt");
  EXPECT_EQ(solver.exit_code, 64) << solver.output;
  EXPECT_NE(solver.output.find("use auto, ippe, sqpnp or iterative"), std::string::npos)
      << solver.output;
}

}  // namespace
}  // namespace armlab::vision
