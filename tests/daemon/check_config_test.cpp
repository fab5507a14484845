// `armlabd check-config` as people run it: every file of a config directory is read, each problem
// printed as file:line:column, and the exit code is 78 (EX_CONFIG) so systemd does not
// restart-loop.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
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

CommandRun check_config(const fs::path& dir) {
  const char* other = std::getenv("ARMLABD");  // to run these against another build
  return armlab::testing::run_command(std::string(other && *other ? other : ARMLABD_PATH) +
                                      " check-config " + dir.string());
}

// A copy of config/ with one line of one file replaced.
fs::path broken_copy(const std::string& file, const std::string& from, const std::string& to) {
  fs::path dir = fs::temp_directory_path() / ("armlab_check_config_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::copy(armlab::testing::source_path("config"), dir, fs::copy_options::recursive);
  std::ifstream in(dir / file);
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  std::ofstream(dir / file) << s;
  return dir;
}

TEST(CheckConfig, TheShippedConfigPassesAndEveryFileIsListed) {
  const CommandRun r = check_config(armlab::testing::source_path("config"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"armlabd.yaml: ok: cell sim", "rx200.yaml: ok", "camera.yaml: ok",
                        "board.yaml: ok", "sim/pick_n_stack.yaml: ok", "config ok"}) {
    EXPECT_NE(r.output.find(f), std::string::npos) << f << "\n" << r.output;
  }
}

TEST(CheckConfig, ATypoInACameraKeyIsReportedWithItsLocationAndExit78) {
  const fs::path dir = broken_copy("camera.yaml", "frame_rate:", "frame_rat:");
  const CommandRun r = check_config(dir);
  EXPECT_EQ(r.exit_code, 78);
  EXPECT_NE(r.output.find((dir / "camera.yaml").string() + ":"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("unknown key 'frame_rat' (did you mean 'frame_rate'?)"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("nothing was changed"), std::string::npos);
  fs::remove_all(dir);
}

TEST(CheckConfig, ABadTorquePolicyInTheDaemonFileIsReportedAtItsLineWithExit78) {
  // The line the shipped file has its fault policy on.
  int line = 0;
  std::ifstream shipped(armlab::testing::source_path("config/armlabd.yaml"));
  for (std::string text; std::getline(shipped, text);) {
    ++line;
    if (text.rfind("  fault_policy: hold", 0) == 0) break;
  }
  const fs::path dir =
      broken_copy("armlabd.yaml", "fault_policy: hold", "fault_policy: torque-off");
  const CommandRun r = check_config(dir);
  EXPECT_EQ(r.exit_code, 78) << r.output;
  EXPECT_NE(r.output.find("armlabd.yaml: 1 error(s)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find((dir / "armlabd.yaml").string() + ":" + std::to_string(line) +
                          ":17: safety.fault_policy: 'torque-off' is not one of: hold, "
                          "torque_off (did you mean 'torque_off'?)"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("rx200.yaml: ok"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

TEST(CheckConfig, AMisspeltSceneInTheDaemonFileIsMissingWithTheNearestSuggested) {
  const fs::path dir = broken_copy("armlabd.yaml", "scene: pick_n_stack", "scene: pick_n_stak");
  const CommandRun r = check_config(dir);
  EXPECT_EQ(r.exit_code, 78) << r.output;
  EXPECT_NE(r.output.find((dir / "armlabd.yaml").string() + ": sim.scene: no scene file"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("(did you mean 'pick_n_stack'?)"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

TEST(CheckConfig, WithoutTheDaemonFileItSaysTheBuiltInDefaultsAreUsed) {
  const fs::path dir = broken_copy("rx200.yaml", "name: rx200", "name: rx200");
  fs::remove(dir / "armlabd.yaml");
  const CommandRun r = check_config(dir);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(
      r.output.find("armlabd.yaml: absent: armlabd run uses the built-in defaults (cell: sim)"),
      std::string::npos)
      << r.output;
  fs::remove_all(dir);
}

TEST(CheckConfig, ABadUnitInTheArmIsReportedAndTheOtherFilesStillChecked) {
  const fs::path dir =
      broken_copy("rx200.yaml", "tool_length: 158.575 mm", "tool_length: 158.575 kg");
  const CommandRun r = check_config(dir);
  EXPECT_EQ(r.exit_code, 78);
  EXPECT_NE(r.output.find("tool_length: unit 'kg' does not fit here"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("board.yaml: ok"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

TEST(CheckConfig, ANameWrittenTwiceInTheArmIsRefusedWithBothPlaces) {
  const fs::path dir = broken_copy("rx200.yaml", "name: rx200\n", "name: rx200\nname: rx250\n");
  const CommandRun r = check_config(dir);
  EXPECT_EQ(r.exit_code, 78) << r.output;
  EXPECT_NE(r.output.find((dir / "rx200.yaml").string() +
                          ":4:1: name: duplicate key 'name' (first at line 3, column 1)"),
            std::string::npos)
      << r.output;
  fs::remove_all(dir);
}

TEST(CheckConfig, ASleepPoseOutsideTheJointLimitsIsRefusedAtTheJoint) {
  const fs::path dir = broken_copy("rx200.yaml", "sleep: [0, -1.80,", "sleep: [0, -1.95,");
  const CommandRun r = check_config(dir);
  EXPECT_EQ(r.exit_code, 78) << r.output;
  EXPECT_NE(r.output.find(":14: poses.sleep[1]: shoulder -111.7 deg is below its min -108.0 deg"),
            std::string::npos)
      << r.output;
  fs::remove_all(dir);
}

}  // namespace
