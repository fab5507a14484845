// `armlabd check-task FILE|NAME` as people run it: a shipped task by name prints its plan and
// exits 0; a wrong task prints every error with the file's name and exits 65 (EX_DATAERR).

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "support/command.hpp"
#include "support/property.hpp"

namespace fs = std::filesystem;

namespace {

using armlab::testing::CommandRun;

CommandRun armlabd(const std::string& args) {
  const char* other = std::getenv("ARMLABD");
  return armlab::testing::run_command(std::string(other && *other ? other : ARMLABD_PATH) + " " +
                                      args);
}

fs::path write_task(const std::string& name, const std::string& text) {
  fs::path path =
      fs::temp_directory_path() / ("armlab_check_task_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(path) << text;
  return path;
}

TEST(CheckTask, AShippedTaskByNamePrintsItsPlanWithIkAndClearanceAndExits0) {
  const CommandRun r =
      armlabd("check-task line_em_up --config " + armlab::testing::source_path("config"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("tasks/line_em_up.yaml: ok: line_em_up, event line_em_up, levels 1, 2"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("red (60.0, -120.0, 19.0) mm: IK ["), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("clearance 19.0 mm"), std::string::npos) << r.output;
}

TEST(CheckTask, RepeatsAreUnrolledInThePlan) {
  const fs::path task =
      write_task("repeat.yaml", "name: r\nsteps:\n  - repeat: {times: 2, steps: [move: home]}\n");
  const CommandRun r = armlabd("check-task " + task.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("1#1.1: move to home"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("1#2.1: move to home"), std::string::npos) << r.output;
  fs::remove(task);
}

TEST(CheckTask, EveryErrorCarriesTheFileNameAndTheExitCodeIs65) {
  const fs::path task = write_task(
      "bad.yaml", "name: bad\nsteps:\n  - pick: {colour: pink}\n  - place: {at: [0, 900 mm]}\n");
  const CommandRun r = armlabd("check-task " + task.string());
  EXPECT_EQ(r.exit_code, 65) << r.output;
  EXPECT_NE(r.output.find(task.string() + ":3:20: steps[0].pick.colour: 'pink' is not one of"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find(task.string() + ":4:17: steps[1].place.at: the arm cannot reach"),
            std::string::npos)
      << r.output;
  std::istringstream lines(r.output);
  for (std::string line; std::getline(lines, line);)
    EXPECT_NE(line.find(task.string()), std::string::npos) << line;
  EXPECT_EQ(r.output.find(": ok:"), std::string::npos) << r.output;
  fs::remove(task);
}

TEST(CheckTask, AMissingTaskIsAnErrorNamingWhereItLooked) {
  const CommandRun r =
      armlabd("check-task no_such_task --config " + armlab::testing::source_path("config"));
  EXPECT_EQ(r.exit_code, 65) << r.output;
  EXPECT_NE(r.output.find("tasks/no_such_task.yaml: cannot open the task file"), std::string::npos)
      << r.output;
}

TEST(CheckTask, CheckConfigChecksEveryShippedTask) {
  const CommandRun r = armlabd("check-config " + armlab::testing::source_path("config"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  for (const char* t :
       {"pick_n_stack", "pick_n_sort", "line_em_up", "stack_em_high", "to_the_sky"}) {
    EXPECT_NE(r.output.find("tasks/" + std::string(t) + ".yaml: ok: " + t), std::string::npos)
        << t << "\n"
        << r.output;
  }
}

}  // namespace
