// armlabd.yaml as a lab writes it: the shipped file, each kind of mistake with its place and words,
// paths relative to the file's folder, and a full hardware config read field by field.

#include "armlab/cell/cell_config.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "support/property.hpp"

namespace armlab::cell {
namespace {
namespace fs = std::filesystem;

constexpr const char* kName = "/labs/a/config/armlabd.yaml";

// Every diagnostic of a text, as people see them.
std::vector<std::string> errors_of(const std::string& text) {
  config::Diagnostics diagnostics;
  (void)parse_cell_config(text, kName, diagnostics);
  std::vector<std::string> out;
  for (const auto& d : diagnostics.items()) out.push_back(d.str());
  return out;
}

// The one diagnostic of a text that has exactly one mistake.
std::string error_of(const std::string& text) {
  const auto errors = errors_of(text);
  EXPECT_EQ(errors.size(), 1u) << ::testing::PrintToString(errors);
  return errors.empty() ? std::string() : errors.front();
}

// A minimal valid hardware section, for texts about something else.
constexpr const char* kHardware =
    "hardware:\n"
    "  port: /dev/ttyDXL\n"
    "  camera: {source: replay, dir: /replay}\n";

// A temporary folder, removed at the end of the test.
struct TempDir {
  fs::path path =
      fs::temp_directory_path() / ("armlab_cell_config_" + std::to_string(::getpid()) + "_" +
                                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
  TempDir() { fs::create_directories(path); }
  ~TempDir() { fs::remove_all(path); }
};

TEST(CellConfig, TheShippedFileLoadsAsTheSimulatedCellWithTheDefaultSafetyValues) {
  const fs::path config = armlab::testing::source_path("config");
  const CellConfig c = load_cell_config(config / "armlabd.yaml");
  EXPECT_EQ(c.cell, CellKind::kSim);
  EXPECT_EQ(c.sim.scene_file,
            (fs::absolute(config) / "sim" / "pick_n_stack.yaml").lexically_normal());
  EXPECT_TRUE(fs::exists(c.sim.scene_file)) << c.sim.scene_file;
  EXPECT_FALSE(c.sim.seed);
  ASSERT_TRUE(c.hardware);
  EXPECT_EQ(c.hardware->port, "/dev/ttyDXL");
  EXPECT_EQ(c.hardware->camera.source, CameraSourceKind::kReplay);
  EXPECT_DOUBLE_EQ(c.control.rate_hz, 200.0);
  EXPECT_TRUE(c.control.realtime_scheduling);
  EXPECT_TRUE(c.socket.empty());
  EXPECT_TRUE(c.state_dir.empty());
  // The file says its safety values are the defaults: they must be.
  const control::SafetyConfig d;
  EXPECT_DOUBLE_EQ(c.safety.limit_margin_rad, d.limit_margin_rad);
  EXPECT_DOUBLE_EQ(c.safety.velocity_margin, d.velocity_margin);
  EXPECT_DOUBLE_EQ(c.safety.following_error_rad, d.following_error_rad);
  EXPECT_DOUBLE_EQ(c.safety.following_lag_s, d.following_lag_s);
  EXPECT_DOUBLE_EQ(c.safety.following_error_time_s, d.following_error_time_s);
  EXPECT_EQ(c.safety.max_consecutive_bus_failures, d.max_consecutive_bus_failures);
  EXPECT_DOUBLE_EQ(c.safety.command_stale_s, d.command_stale_s);
  EXPECT_DOUBLE_EQ(c.safety.command_mismatch_rad, d.command_mismatch_rad);
  EXPECT_DOUBLE_EQ(c.safety.estop_deceleration_rad_s2, d.estop_deceleration_rad_s2);
  EXPECT_EQ(c.safety.fault_policy, d.fault_policy);
  EXPECT_EQ(c.safety.estop_policy, d.estop_policy);
  EXPECT_DOUBLE_EQ(c.safety.reboot_wait_s, d.reboot_wait_s);
}

TEST(CellConfig, WithoutTheFileTheDaemonRunsTheSimulatedCellFromThatFolder) {
  TempDir dir;
  const CellConfig c = load_cell_config_in(dir.path);
  EXPECT_EQ(c.cell, CellKind::kSim);
  EXPECT_EQ(c.sim.scene_file, dir.path / "sim" / "pick_n_stack.yaml");
  EXPECT_FALSE(c.hardware);
  EXPECT_TRUE(c.file.empty());

  std::ofstream(dir.path / "armlabd.yaml") << "cell: sim\nsim: {scene: other}\n";
  EXPECT_EQ(load_cell_config_in(dir.path).sim.scene_file, dir.path / "sim" / "other.yaml");
}

TEST(CellConfig, AMisspeltSectionIsUnknownWithTheNearestKeySuggested) {
  EXPECT_EQ(error_of("cell: sim\nsefty:\n  limit_margin: 1 deg\n"),
            std::string(kName) + ":2:1: sefty: unknown key 'sefty' (did you mean 'safety'?)");
  EXPECT_EQ(error_of("control:\n  rat: 100\n"),
            std::string(kName) + ":2:3: control.rat: unknown key 'rat' (did you mean 'rate'?)");
}

TEST(CellConfig, AWrongTypeNamesWhatWasExpectedAndWhatWasFound) {
  EXPECT_EQ(error_of("control:\n  rate: [200]\n"),
            std::string(kName) +
                ":2:9: control.rate: expected a number in Hz or a string with a unit, got a list");
  EXPECT_EQ(error_of("hardware: /dev/ttyDXL\n"),
            std::string(kName) +
                ":1:11: hardware: expected a mapping (key: value lines), got '/dev/ttyDXL'");
  EXPECT_EQ(
      error_of("control: {realtime: sometimes}\n"),
      std::string(kName) + ":1:21: control.realtime: expected true or false, got 'sometimes'");
}

TEST(CellConfig, AMisspeltCellWordListsTheWordsAndSuggestsOne) {
  EXPECT_EQ(error_of(std::string("cell: hardwre\n") + kHardware),
            std::string(kName) +
                ":1:7: cell: 'hardwre' is not one of: sim, hardware (did you mean 'hardware'?)");
}

TEST(CellConfig, TheHardwareCellNeedsAHardwareSectionAndSaysWhatGoesInIt) {
  const std::string e = error_of("control: {rate: 200}\ncell: hardware\n");
  EXPECT_EQ(
      e.rfind(std::string(kName) + ":2:7: cell: the hardware cell needs a hardware: section", 0),
      0u)
      << e;
  EXPECT_NE(e.find("port:"), std::string::npos) << e;
  EXPECT_NE(e.find("camera:"), std::string::npos) << e;
}

TEST(CellConfig, TheHardwareSectionIsCheckedEvenForTheSimulatedCell) {
  const auto errors =
      errors_of("cell: sim\nhardware:\n  prot: /dev/ttyDXL\n  camera: {source: replay, dir: x}\n");
  ASSERT_EQ(errors.size(), 2u) << ::testing::PrintToString(errors);
  EXPECT_NE(errors[0].find(":3:3: hardware: missing required key 'port'"), std::string::npos)
      << errors[0];
  EXPECT_EQ(errors[1],
            std::string(kName) + ":3:3: hardware.prot: unknown key 'prot' (did you mean 'port'?)");
}

TEST(CellConfig, AReplayWithoutItsFolderIsReportedAtTheSourceWithWhatToAdd) {
  const std::string e = error_of(
      "cell: hardware\n"
      "hardware:\n"
      "  port: /dev/ttyDXL\n"
      "  camera:\n"
      "    source: replay\n"
      "    frame_rate: 30 Hz\n");
  EXPECT_EQ(e.rfind(std::string(kName) + ":5:13: hardware.camera.source: a replay needs dir:", 0),
            0u)
      << e;
  EXPECT_NE(e.find("add dir: under camera:"), std::string::npos) << e;
  // The RealSense needs no folder.
  EXPECT_TRUE(
      errors_of("cell: hardware\nhardware: {port: /dev/ttyDXL, camera: {source: realsense}}\n")
          .empty());
}

TEST(CellConfig, ANegativeRateIsOutOfRangeAtItsValue) {
  EXPECT_EQ(error_of("control:\n  rate: -200\n"),
            std::string(kName) + ":2:9: control.rate: -200 Hz is out of range [10, 1000]");
  EXPECT_EQ(
      error_of(
          "hardware:\n  port: /dev/ttyDXL\n  camera: {source: realsense, frame_rate: -30 Hz}\n"),
      std::string(kName) + ":3:43: hardware.camera.frame_rate: -30 Hz is out of range [0.1, 1000]");
}

TEST(CellConfig, ASafetyValueOutOfRangeGivesTheRangeInDegreesWhatItIsAndTheDefault) {
  EXPECT_EQ(error_of("safety:\n  limit_margin: 40 deg\n"),
            std::string(kName) +
                ":2:17: safety.limit_margin: 40 deg is out of range: give 0 deg to 20 deg (the "
                "tolerated overshoot of a position limit; default 2.005 deg)");
  EXPECT_EQ(
      error_of("safety: {reboot_wait: 20 s}\n"),
      std::string(kName) +
          ":1:23: safety.reboot_wait: 20 s is out of range: give 0.1 s to 10 s (the wait after "
          "rebooting a servo before torque comes back; default 1.5 s)");
  EXPECT_EQ(error_of("safety: {max_consecutive_bus_failures: 0}\n"),
            std::string(kName) +
                ":1:40: safety.max_consecutive_bus_failures: 0 is out of range [1, 1000]");
  EXPECT_EQ(
      error_of("safety: {following_lag: 3 kg}\n"),
      std::string(kName) +
          ":1:25: safety.following_lag: unit 'kg' does not fit here; accepted: s, ms, us, min");
}

TEST(CellConfig, ABadTorquePolicyListsTheTwoWords) {
  EXPECT_EQ(error_of("safety:\n  fault_policy: torque-off\n"),
            std::string(kName) +
                ":2:17: safety.fault_policy: 'torque-off' is not one of: hold, torque_off (did you "
                "mean 'torque_off'?)");
  EXPECT_EQ(
      error_of("safety:\n  estop_policy: brake\n"),
      std::string(kName) + ":2:17: safety.estop_policy: 'brake' is not one of: hold, torque_off");
}

TEST(CellConfig, AKeyWrittenTwiceIsRefusedWithBothPlaces) {
  const auto errors = errors_of(std::string("cell: sim\n") + kHardware + "cell: hardware\n");
  ASSERT_FALSE(errors.empty());
  EXPECT_EQ(
      errors[0].rfind(
          std::string(kName) + ":5:1: cell: duplicate key 'cell' (first at line 1, column 1)", 0),
      0u)
      << errors[0];
}

TEST(CellConfig, EveryMistakeOfAFileIsReportedInOneRun) {
  const auto errors = errors_of(
      "cell: hardwre\n"
      "control: {rate: 0}\n"
      "safety: {fault_policy: off, sefty: 1}\n"
      "state_dr: /tmp\n");
  ASSERT_EQ(errors.size(), 5u) << ::testing::PrintToString(errors);
  for (const char* at : {":1:7: cell:", ":2:17: control.rate:", ":3:24: safety.fault_policy:",
                         ":3:29: safety.sefty:", ":4:1: state_dr:"}) {
    EXPECT_TRUE(std::any_of(errors.begin(), errors.end(), [&](const std::string& e) {
      return e.find(at) != std::string::npos;
    })) << at;
  }
}

TEST(CellConfig, RelativePathsAreTakenFromTheFilesFolder) {
  const CellConfig c = parse_cell_config(
      "cell: hardware\n"
      "sim: {scene: ./scenes/mine.yaml}\n"
      "hardware: {port: /dev/ttyDXL, camera: {source: replay, dir: ../replay}}\n"
      "socket: /run/lab/armlabd.sock\n"
      "state_dir: state\n",
      kName);
  EXPECT_EQ(c.sim.scene_file, fs::path("/labs/a/config/scenes/mine.yaml"));
  ASSERT_TRUE(c.hardware);
  EXPECT_EQ(c.hardware->camera.replay_dir, fs::path("/labs/a/replay"));
  EXPECT_EQ(c.socket, fs::path("/run/lab/armlabd.sock"));
  EXPECT_EQ(c.state_dir, fs::path("/labs/a/config/state"));
  // A scene name is a file in sim/ next to armlabd.yaml, with or without .yaml.
  EXPECT_EQ(parse_cell_config("sim: {scene: to_the_sky}\n", kName).sim.scene_file,
            fs::path("/labs/a/config/sim/to_the_sky.yaml"));
  EXPECT_EQ(parse_cell_config("sim: {scene: to_the_sky.yaml}\n", kName).sim.scene_file,
            fs::path("/labs/a/config/sim/to_the_sky.yaml"));

  // A file given by a relative path resolves against its own folder, not the working directory.
  TempDir dir;
  fs::create_directories(dir.path / "etc");
  std::ofstream(dir.path / "etc" / "armlabd.yaml") << "state_dir: ../state\n";
  const fs::path previous = fs::current_path();
  fs::current_path(dir.path);
  const CellConfig loaded = load_cell_config("etc/armlabd.yaml");
  fs::current_path(previous);
  EXPECT_EQ(loaded.state_dir, (dir.path / "state").lexically_normal());
}

TEST(CellConfig, AFullHardwareConfigReadsEveryField) {
  const CellConfig c = parse_cell_config(
      "cell: hardware\n"
      "sim: {scene: line_em_up, seed: 42}\n"
      "hardware:\n"
      "  port: /dev/ttyUSB1\n"
      "  camera:\n"
      "    source: replay\n"
      "    dir: /data/replay\n"
      "    frame_rate: 15 Hz\n"
      "    loop: false\n"
      "control:\n"
      "  rate: 500 Hz\n"
      "  realtime: false\n"
      "safety:\n"
      "  limit_margin: 3 deg\n"
      "  velocity_margin: 0.5\n"
      "  following_error: 10 deg\n"
      "  following_lag: 50 ms\n"
      "  following_error_time: 300 ms\n"
      "  max_consecutive_bus_failures: 7\n"
      "  command_stale: 0.5 s\n"
      "  command_mismatch: 2 deg\n"
      "  estop_deceleration: 4 rad/s^2\n"
      "  fault_policy: torque_off\n"
      "  estop_policy: torque_off\n"
      "  reboot_wait: 2 s\n"
      "socket: /run/lab.sock\n"
      "state_dir: /var/lib/lab\n",
      kName);
  EXPECT_EQ(c.cell, CellKind::kHardware);
  EXPECT_EQ(c.sim.scene_file, fs::path("/labs/a/config/sim/line_em_up.yaml"));
  EXPECT_EQ(c.sim.seed, std::optional<std::uint64_t>(42));
  ASSERT_TRUE(c.hardware);
  EXPECT_EQ(c.hardware->port, "/dev/ttyUSB1");
  EXPECT_EQ(c.hardware->camera.source, CameraSourceKind::kReplay);
  EXPECT_EQ(c.hardware->camera.replay_dir, fs::path("/data/replay"));
  EXPECT_DOUBLE_EQ(c.hardware->camera.frame_rate_hz, 15.0);
  EXPECT_FALSE(c.hardware->camera.loop);
  EXPECT_DOUBLE_EQ(c.control.rate_hz, 500.0);
  EXPECT_FALSE(c.control.realtime_scheduling);
  EXPECT_NEAR(c.safety.limit_margin_rad, deg_to_rad(3), 1e-12);
  EXPECT_DOUBLE_EQ(c.safety.velocity_margin, 0.5);
  EXPECT_NEAR(c.safety.following_error_rad, deg_to_rad(10), 1e-12);
  EXPECT_NEAR(c.safety.following_lag_s, 0.05, 1e-12);
  EXPECT_NEAR(c.safety.following_error_time_s, 0.3, 1e-12);
  EXPECT_EQ(c.safety.max_consecutive_bus_failures, 7);
  EXPECT_DOUBLE_EQ(c.safety.command_stale_s, 0.5);
  EXPECT_NEAR(c.safety.command_mismatch_rad, deg_to_rad(2), 1e-12);
  EXPECT_DOUBLE_EQ(c.safety.estop_deceleration_rad_s2, 4.0);
  EXPECT_EQ(c.safety.fault_policy, control::TorquePolicy::kTorqueOff);
  EXPECT_EQ(c.safety.estop_policy, control::TorquePolicy::kTorqueOff);
  EXPECT_DOUBLE_EQ(c.safety.reboot_wait_s, 2.0);
  EXPECT_EQ(c.socket, fs::path("/run/lab.sock"));
  EXPECT_EQ(c.state_dir, fs::path("/var/lib/lab"));
  EXPECT_EQ(c.file, fs::path(kName));
}

TEST(CellConfig, AnEmptySectionMeansItsDefaults) {
  const CellConfig c = parse_cell_config("sim:\nsafety:\ncontrol:\nsocket:\nstate_dir:\n", kName);
  EXPECT_EQ(c.cell, CellKind::kSim);
  EXPECT_DOUBLE_EQ(c.control.rate_hz, 200.0);
  EXPECT_EQ(c.safety.fault_policy, control::TorquePolicy::kHold);
  EXPECT_TRUE(c.socket.empty());
  EXPECT_TRUE(c.state_dir.empty());
}

TEST(CellConfigPaths, TheShippedFileFindsItsScene) {
  const CellConfig c = load_cell_config(armlab::testing::source_path("config/armlabd.yaml"));
  EXPECT_TRUE(check_paths(c).empty()) << ::testing::PrintToString(check_paths(c).size());
}

TEST(CellConfigPaths, AMisspeltSceneNameIsMissingWithTheNearestSceneSuggested) {
  TempDir dir;
  fs::create_directories(dir.path / "sim");
  std::ofstream(dir.path / "sim" / "pick_n_stack.yaml") << "name: pick_n_stack\n";
  std::ofstream(dir.path / "armlabd.yaml") << "sim: {scene: pick_n_stak}\n";
  const auto problems = check_paths(load_cell_config(dir.path / "armlabd.yaml"));
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].str(), (dir.path / "armlabd.yaml").string() +
                                   ": sim.scene: no scene file " +
                                   (dir.path / "sim" / "pick_n_stak.yaml").string() +
                                   ": the scenes are the .yaml files in " +
                                   (dir.path / "sim").string() + " (did you mean 'pick_n_stack'?)");
}

TEST(CellConfigPaths, TheHardwareCellNeedsADeviceAtItsPortAndItsReplayFolder) {
  TempDir dir;
  std::ofstream(dir.path / "not_a_device") << "plain file\n";
  const auto problems_of = [&](const std::string& port, const std::string& replay) {
    std::vector<std::string> out;
    const CellConfig c = parse_cell_config("cell: hardware\nhardware: {port: " + port +
                                               ", camera: {source: replay, dir: " + replay + "}}\n",
                                           (dir.path / "armlabd.yaml").string());
    for (const auto& d : check_paths(c)) out.push_back(d.str());
    return out;
  };
  EXPECT_TRUE(problems_of("/dev/null", dir.path.string()).empty());

  auto problems = problems_of("/dev/armlab_no_such_port", "missing_replay");
  ASSERT_EQ(problems.size(), 2u) << ::testing::PrintToString(problems);
  EXPECT_NE(
      problems[0].find("hardware.port: no device /dev/armlab_no_such_port: is the U2D2 plugged in"),
      std::string::npos)
      << problems[0];
  EXPECT_NE(
      problems[1].find("hardware.camera.dir: no folder " + (dir.path / "missing_replay").string()),
      std::string::npos)
      << problems[1];

  problems = problems_of((dir.path / "not_a_device").string(), dir.path.string());
  ASSERT_EQ(problems.size(), 1u) << ::testing::PrintToString(problems);
  EXPECT_NE(problems[0].find("is not a serial device (a character device)"), std::string::npos)
      << problems[0];
}

TEST(CellConfigPaths, TheSimulatedCellDoesNotLookForTheArmsPort) {
  const CellConfig c = parse_cell_config(
      "cell: sim\nhardware: {port: /dev/armlab_no_such_port, camera: {source: realsense}}\n",
      armlab::testing::source_path("config/armlabd.yaml"));
  EXPECT_TRUE(check_paths(c).empty());
}

TEST(CellConfig, ParsingThrowsOneConfigErrorHoldingEveryDiagnostic) {
  try {
    (void)parse_cell_config("cell: hardwre\ncontrol: {rate: 1}\n", kName);
    FAIL() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.diagnostics().size(), 2u);
  }
}

}  // namespace
}  // namespace armlab::cell

namespace armlab::cell {
namespace {

TEST(CellConfigWeb, ThePageIsOnLoopbackByDefaultOffWithFalseAndNeedsATokenElsewhere) {
  const CellConfig shipped = parse_cell_config("cell: sim\n", "armlabd.yaml");
  EXPECT_TRUE(shipped.web.enabled);
  EXPECT_EQ(shipped.web.address, "127.0.0.1");
  EXPECT_EQ(shipped.web.port, 8080u);
  EXPECT_FALSE(parse_cell_config("web: false\n", "armlabd.yaml").web.enabled);
  const CellConfig lab = parse_cell_config(
      "web: {address: 0.0.0.0, port: 9090, token: a-long-enough-secret}\n", "armlabd.yaml");
  EXPECT_EQ(lab.web.address, "0.0.0.0");
  EXPECT_EQ(lab.web.port, 9090u);
  EXPECT_EQ(lab.web.token, "a-long-enough-secret");
  config::Diagnostics d;
  (void)parse_cell_config("web:\n  address: 0.0.0.0\n", "armlabd.yaml", d);
  ASSERT_EQ(d.items().size(), 1u);
  EXPECT_NE(d.items()[0].str().find("armlabd.yaml:2:12: web.address"), std::string::npos)
      << d.items()[0].str();
  EXPECT_NE(d.items()[0].str().find("needs web.token"), std::string::npos) << d.items()[0].str();
  config::Diagnostics port;
  (void)parse_cell_config("web: {port: 70000}\n", "armlabd.yaml", port);
  EXPECT_EQ(port.items().size(), 1u);
}

TEST(CellConfigWeb, TheTokenMayComeFromAFileOnlyItsOwnerReads) {
  TempDir dir;
  const fs::path file = dir.path / "web-token";
  std::ofstream(file) << "a-long-enough-secret-from-a-file\n";
  fs::permissions(file, fs::perms::owner_read | fs::perms::owner_write);
  const std::string yaml = "web: {address: 0.0.0.0, token_file: " + file.string() + "}\n";
  EXPECT_EQ(parse_cell_config(yaml, "armlabd.yaml").web.token, "a-long-enough-secret-from-a-file");
  const auto refused = [](const std::string& text) {
    config::Diagnostics d;
    (void)parse_cell_config(text, "armlabd.yaml", d);
    return d.empty() ? std::string("(accepted)") : d.items()[0].str();
  };
  fs::permissions(file, fs::perms::others_read, fs::perm_options::add);
  EXPECT_NE(refused(yaml).find("readable by everyone: chmod 600"), std::string::npos)
      << refused(yaml);
  EXPECT_NE(refused("web: {address: 0.0.0.0, token_file: " + (dir.path / "none").string() + "}\n")
                .find("cannot read"),
            std::string::npos);
  fs::permissions(file, fs::perms::others_read, fs::perm_options::remove);
  EXPECT_NE(refused("web: {token: a-long-enough-secret, token_file: " + file.string() + "}\n")
                .find("not both"),
            std::string::npos);
  std::ofstream(file) << "short\n";
  EXPECT_NE(refused(yaml).find("needs web.token or web.token_file"), std::string::npos)
      << refused(yaml);
}

}  // namespace
}  // namespace armlab::cell
