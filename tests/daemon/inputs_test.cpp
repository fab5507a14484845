// The doors people open first, as they open them: every command given a broken config file, a
// port that is not a serial port, and the command-line values nobody meant. Each is refused with
// a message that says what and where, and an exit code scripts and systemd can act on (78 config,
// 64 usage, 73 cannot create, 1 failure), never an abort.
//
// Set ARMLABD to run them against another armlabd build (default: this tree's).

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "support/command.hpp"
#include "support/property.hpp"

namespace fs = std::filesystem;

namespace {

using armlab::testing::CommandRun;

std::string armlabd() {
  const char* other = std::getenv("ARMLABD");
  return other && *other ? other : ARMLABD_PATH;
}

// Every command runs under a time limit: one that starts the cell instead of refusing would
// otherwise hang the suite.
CommandRun armlabd_run(const std::string& args) {
  return armlab::testing::run_command("timeout 120 " + armlabd() + " " + args);
}

fs::path scratch(const std::string& name) {
  return fs::temp_directory_path() / ("armlab_inputs_" + name + "_" + std::to_string(::getpid()));
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A copy of config/ with one piece of text in one file replaced.
fs::path broken_config(const std::string& file, const std::string& from, const std::string& to) {
  fs::path dir = scratch("config_" + fs::path(file).stem().string());
  fs::remove_all(dir);
  fs::copy(armlab::testing::source_path("config"), dir, fs::copy_options::recursive);
  std::string s = read_text(dir / file);
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  std::ofstream(dir / file) << s;
  return dir;
}

struct BrokenFile {
  std::string file;
  std::string from;
  std::string to;
  std::vector<std::string> commands;  // each reads that file; --config <dir> is appended
};

// A config error in any file any command reads ends that command with 78 and the file:line.
TEST(ConfigErrors, EveryCommandExits78WithTheFileAndLine) {
  const std::string socket = scratch("socket").string() + ".sock";
  const std::vector<BrokenFile> cases{
      {"camera.yaml",
       "frame_rate:",
       "frame_rat:",
       {"run --no-realtime --socket " + socket, "sim run", "sim run --realtime",
        "eval calibration --quick",
        "sim snapshot --scene pick_n_stack --out " + scratch("snap").string()}},
      {"board.yaml",
       "size: 25 mm",
       "size: 25 kg",
       {"run --no-realtime --socket " + socket, "sim run", "eval calibration --quick",
        "scene score pick_n_stack"}},
      {"rx200.yaml",
       "tool_length: 158.575 mm",
       "tool_length: 158.575 kg",
       {"run --no-realtime --socket " + socket, "sim run", "waypoints", "fk 0 0 0 0 0",
        "ik 250mm 150mm 20mm", "sim servos", "eval calibration --quick"}},
      {"sim/pick_n_stack.yaml", "seed: 1", "sed: 1", {"sim run", "scene show pick_n_stack"}},
  };
  for (const BrokenFile& c : cases) {
    const fs::path dir = broken_config(c.file, c.from, c.to);
    const std::string where = (dir / c.file).string() + ":";
    for (const std::string& command : c.commands) {
      const CommandRun r = armlabd_run(command + " --config " + dir.string());
      EXPECT_EQ(r.exit_code, 78) << c.file << ": armlabd " << command << "\n" << r.output;
      EXPECT_NE(r.output.find(where), std::string::npos)
          << c.file << ": armlabd " << command << "\n"
          << r.output;
    }
    const CommandRun check = armlabd_run("check-config " + dir.string());
    EXPECT_EQ(check.exit_code, 78) << c.file << "\n" << check.output;
    fs::remove_all(dir);
  }
  EXPECT_FALSE(fs::exists(socket)) << "a daemon with a broken config made its socket";
}

// ---- serial ports ------------------------------------------------------------------------------

TEST(SerialPorts, APortThatIsNotATtyIsRefusedAsNotASerialPortWithExit1) {
  const fs::path file = scratch("plain_file");
  std::ofstream(file) << "not a tty\n";
  for (const std::string& port :
       {std::string("/dev/null"), std::string("/dev/zero"), file.string()}) {
    for (const std::string& command :
         {"servo scan --port " + port, "servo read --port " + port + " 1 goal_position",
          "waypoints --port " + port}) {
      const CommandRun r = armlabd_run(command);
      EXPECT_EQ(r.exit_code, 1) << "armlabd " << command << "\n" << r.output;
      EXPECT_NE(r.output.find(port + ": not a serial port ("), std::string::npos)
          << "armlabd " << command << "\n"
          << r.output;
      EXPECT_EQ(r.output.find("terminate"), std::string::npos) << r.output;
    }
  }
  fs::remove(file);
}

// ---- fk and ik ----------------------------------------------------------------------------------

// Runs armlabd with `args`; expects its exit code and a piece of what it printed.
CommandRun expect_run(const std::string& args, int exit_code, const std::string& text) {
  CommandRun r = armlabd_run(args);
  EXPECT_EQ(r.exit_code, exit_code) << "armlabd " << args << "\n" << r.output;
  EXPECT_NE(r.output.find(text), std::string::npos)
      << "armlabd " << args << ": no '" << text << "' in\n"
      << r.output;
  return r;
}

TEST(Kinematics, FkRefusesAnAngleNoJointCanHaveInsteadOfPrintingNaN) {
  const CommandRun r =
      expect_run("fk 1e308 0 0 0 0", 64, "joint 1: 1e308 is outside [-360, 360] deg");
  EXPECT_EQ(r.output.find("nan"), std::string::npos) << r.output;
  expect_run("fk 0 0 1e308 0 0 --json", 64, "joint 3: 1e308 is outside");
}

TEST(Kinematics, FkTakesNegativeNumbersAsAnglesAndRefusesMinusInfinityAsNotFinite) {
  expect_run("fk -0.5 0 0 0 0", 0, "-28.65");
  expect_run("fk 0 -.5 0 0 0", 0, "-28.65");
  expect_run("fk -inf 0 0 0 0", 64, "joint 1: '-inf' is not a finite number");
  expect_run("fk 0 0 0 0 0 --jsn", 64, "unknown option --jsn");
}

TEST(Kinematics, FkNamesEachJointOutsideItsLimits) {
  expect_run(
      "fk 200deg 0 100deg 0 0", 0,
      "OUTSIDE the joint limits: waist 200.0 deg > max 180.0 deg, elbow 100.0 deg > max 93.0 deg");
}

TEST(Kinematics, IkRefusesAPointOnTheWaistAxis) {
  const CommandRun r = expect_run("ik 0 0 0", 1, "on the waist axis");
  EXPECT_EQ(r.output.find("yes"), std::string::npos) << "a solution was called valid:\n"
                                                     << r.output;
  const CommandRun json = expect_run("ik 0 0 100mm --json", 1, "\"chosen\": null");
  EXPECT_NE(json.output.find("waist axis"), std::string::npos) << json.output;
  expect_run("ik 0 5mm 140mm", 0, "chosen:");  // 5 mm off the axis is an ordinary point
}

TEST(Kinematics, IkRangeChecksPsiAndTakesNegativePositions) {
  expect_run("ik 250mm 150mm 20mm --psi 400deg", 64, "--psi: 400deg is outside [-90, 90] deg");
  expect_run("ik -.25 150mm 20mm", 0, "x   150.00  y   250.00");
}

// ---- scheduling ---------------------------------------------------------------------------------

// `armlabd run` with neither flag follows armlabd.yaml's control.realtime (true in the shipped
// file); --no-realtime turns it off. CLI11 2.1 set an absent optional flag to false, so the
// service ran its control loop at normal priority whatever the file said.
TEST(Scheduling, RunFollowsTheConfigsRealtimeUnlessToldOtherwise) {
  const auto run_for_a_moment = [](const std::string& flags) {
    return armlab::testing::run_command("timeout -s INT 12 " + armlabd() + " run --web off " +
                                        flags + " --socket " + scratch("rt").string() + ".sock")
        .output;
  };
  const std::string configured = run_for_a_moment("");
  ASSERT_NE(configured.find("realtime: control loop"), std::string::npos) << configured;
  EXPECT_EQ(configured.find("realtime off in config"), std::string::npos) << configured;
  const std::string off = run_for_a_moment("--no-realtime");
  EXPECT_NE(off.find("realtime off in config"), std::string::npos) << off;
}

// ---- seeds --------------------------------------------------------------------------------------

TEST(Seeds, ANegativeOrTooLargeSeedIsAUsageErrorInEveryCommand) {
  for (const std::string& command :
       {"run --no-realtime --socket " + scratch("s").string() + ".sock", std::string("sim run"),
        std::string("scene show pick_n_stack"), std::string("scene score pick_n_stack"),
        "sim snapshot --scene pick_n_stack --out " + scratch("snap").string()}) {
    for (const char* seed : {"-1", "18446744073709551616", "1.5", "seven"}) {
      expect_run(command + " --seed " + seed, 64, std::string("'") + seed + "' is not a seed");
    }
  }
}

// A seed past the int64 range was clamped to 2^63-1 by `sim run` and `run`; every seed up to
// 2^64-1 is the seed given.
TEST(Seeds, ASeedPastTheInt64RangeIsTakenAsGivenNotClamped) {
  expect_run("sim run --motion hold --hold 0.1s --seed 9223372036854775808", 0,
             "(seed 9223372036854775808)");
  expect_run("scene show pick_n_stack --seed 18446744073709551615", 0,
             "seed 18446744073709551615,");
}

// ---- output folders -----------------------------------------------------------------------------

TEST(SimRun, AFramesFolderThatCannotBeMadeFailsBeforeTheRunStarts) {
  const fs::path file = scratch("frames_file");
  std::ofstream(file) << "a file, not a folder\n";
  for (const std::string& frames :
       {std::string("/proc/forbidden"), file.string(), file.string() + "/sub"}) {
    const CommandRun r = armlabd_run("sim run --frames " + frames);
    EXPECT_EQ(r.exit_code, 73) << frames << "\n" << r.output;
    EXPECT_NE(r.output.find("--frames " + frames + ": cannot write there"), std::string::npos)
        << r.output;
    EXPECT_EQ(r.output.find("armlabd sim run: scene"), std::string::npos) << "the run started:\n"
                                                                          << r.output;
  }
  fs::remove(file);
}

}  // namespace
