// `cmake --install` into a DESTDIR, as a lab installs armlabd on the arm's PC (issue 15): every
// file where the unit, udev and the daemon look for it; the unit verified by systemd-analyze; the
// udev rule checked (by `udevadm verify` where this systemd has it, always by a parse of its
// keys); the installed config complete and valid; an edited config kept on the next install.

#include <grp.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "daemon_process.hpp"
#include "support/command.hpp"

namespace {

namespace fs = std::filesystem;
using armlab::testing::CommandRun;
using armlab::testing::run_command;
using armlab::testing::TempDir;

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

CommandRun install_into(const fs::path& destdir) {
  return run_command("DESTDIR=" + destdir.string() + " cmake --install " + ARMLAB_BUILD_DIR +
                     " --prefix /usr/local 2>&1");
}

std::size_t yaml_files(const fs::path& dir) {
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.path().extension() == ".yaml";
  return n;
}

TEST(Install, EveryFileLandsWhereTheUnitUdevAndTheDaemonLookForIt) {
  TempDir dir("armlab_install");
  const fs::path root = dir.path / "root";
  const CommandRun installed = install_into(root);
  ASSERT_EQ(installed.exit_code, 0) << installed.output;

  for (const char* bin : {"usr/local/bin/armlabd", "usr/local/bin/armlabctl"}) {
    struct stat st {};
    ASSERT_EQ(::stat((root / bin).c_str(), &st), 0) << bin;
    EXPECT_TRUE(st.st_mode & S_IXOTH) << bin << " is not executable";
  }
  const fs::path unit = root / "usr/local/lib/systemd/system/armlabd.service";
  const fs::path rule = root / "usr/local/lib/udev/rules.d/99-armlab-u2d2.rules";
  EXPECT_TRUE(fs::is_regular_file(unit));
  EXPECT_TRUE(fs::is_regular_file(rule));
  EXPECT_TRUE(fs::is_regular_file(root / "usr/local/share/doc/armlabd/README.md"));
  EXPECT_TRUE(fs::is_regular_file(root / "usr/local/share/doc/armlabd/docs/config.md"));
  const fs::path etc = root / "etc/armlabd";
  const fs::path shipped = armlab::testing::source_path("config");
  for (const char* f : {"armlabd.yaml", "rx200.yaml", "camera.yaml", "board.yaml"})
    EXPECT_EQ(read(etc / f), read(shipped / f)) << f;
  EXPECT_EQ(yaml_files(etc / "sim"), yaml_files(shipped / "sim"));
  EXPECT_EQ(yaml_files(etc / "tasks"), yaml_files(shipped / "tasks"));

  // The unit: the installed binary and config, its own user, notify with a watchdog, hardened but
  // with the serial port and the camera reachable.
  const std::string text = read(unit);
  for (const char* line :
       {"ExecStart=/usr/local/bin/armlabd run --config /etc/armlabd\n", "Type=notify\n",
        "User=armlab\n", "SupplementaryGroups=dialout video plugdev\n", "WatchdogSec=2s\n",
        "StateDirectory=armlabd\n", "LimitRTPRIO=95\n", "LimitMEMLOCK=infinity\n",
        "ProtectSystem=strict\n", "ProtectHome=yes\n", "NoNewPrivileges=yes\n",
        "DevicePolicy=closed\n", "DeviceAllow=char-ttyUSB rw\n",
        "DeviceAllow=char-video4linux rw\n", "ExecReload=kill -HUP $MAINPID\n"}) {
    EXPECT_NE(text.find(line), std::string::npos) << "the unit lacks " << line << text;
  }
  // systemd's own check, with ExecStart pointed into the DESTDIR (the binary must exist).
  std::string at_root = std::regex_replace(text, std::regex("ExecStart=/usr/local/"),
                                           "ExecStart=" + root.string() + "/usr/local/");
  const fs::path checked = dir.path / "armlabd.service";
  std::ofstream(checked) << at_root;
  const CommandRun verify = run_command("systemd-analyze verify " + checked.string() + " 2>&1");
  EXPECT_EQ(verify.exit_code, 0) << verify.output;
  EXPECT_EQ(verify.output, "") << "systemd-analyze verify warned";

  // The udev rule: every line a comment or KEY OP "VALUE" pairs of keys udev knows.
  const std::regex pair(
      R"re(\s*(SUBSYSTEM|ACTION|ATTRS\{idVendor\}|ATTRS\{idProduct\}|SYMLINK|GROUP|MODE|ENV\{ID_MM_DEVICE_IGNORE\}|ATTR\{device/latency_timer\})(==|\+=|=)"[^"]*"\s*)re");
  std::istringstream lines(read(rule));
  int rules = 0;
  for (std::string line; std::getline(lines, line);) {
    if (line.empty() || line[0] == '#') continue;
    ++rules;
    std::size_t start = 0;
    for (std::size_t comma; start <= line.size(); start = comma + 1) {
      comma = line.find(',', start);
      if (comma == std::string::npos) comma = line.size();
      const std::string field = line.substr(start, comma - start);
      EXPECT_TRUE(std::regex_match(field, pair)) << "not a udev key pair: " << field;
    }
  }
  EXPECT_EQ(rules, 2);
  EXPECT_NE(read(rule).find("ATTRS{idVendor}==\"0403\", ATTRS{idProduct}==\"6014\""),
            std::string::npos);
  EXPECT_NE(read(rule).find("SYMLINK+=\"ttyDXL\""), std::string::npos);
  EXPECT_NE(read(rule).find("ATTR{device/latency_timer}=\"1\""), std::string::npos);
  if (run_command("udevadm verify --help >/dev/null 2>&1").exit_code == 0) {
    const CommandRun udev = run_command("udevadm verify " + rule.string() + " 2>&1");
    EXPECT_EQ(udev.exit_code, 0) << udev.output;
  }

  // The installed daemon reads the installed config as complete and valid.
  const CommandRun check = run_command((root / "usr/local/bin/armlabd").string() +
                                       " check-config " + etc.string() + " 2>&1");
  EXPECT_EQ(check.exit_code, 0) << check.output;

  // Installing again keeps what the lab edited, and puts the shipped file beside it.
  std::ofstream(etc / "armlabd.yaml", std::ios::app) << "# edited by the lab\n";
  const std::string edited = read(etc / "armlabd.yaml");
  const CommandRun again = install_into(root);
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_EQ(read(etc / "armlabd.yaml"), edited);
  EXPECT_EQ(read(etc / "armlabd.yaml.dist"), read(shipped / "armlabd.yaml"));
  EXPECT_NE(again.output.find("Kept (edited): " + (etc / "armlabd.yaml").string()),
            std::string::npos)
      << again.output;
  EXPECT_NE(again.output.find("Up-to-date: " + (etc / "rx200.yaml").string()), std::string::npos)
      << again.output;
  EXPECT_FALSE(fs::exists(etc / "rx200.yaml.dist"));
}

}  // namespace

namespace {

// scripts/install-service's plan on this machine (--dry-run: it prints each command, runs none).
TEST(Install, InstallServicePlansTheUserItsGroupsAndTheUnit) {
  const CommandRun plan = armlab::testing::run_command(
      armlab::testing::source_path("scripts/install-service") + " --dry-run 2>&1");
  ASSERT_EQ(plan.exit_code, 0) << plan.output;
  EXPECT_NE(plan.output.find("+ cmake --install build --prefix /usr/local"), std::string::npos)
      << plan.output;
  if (::getgrnam("armlab") == nullptr) {
    EXPECT_NE(plan.output.find("+ groupadd --system armlab"), std::string::npos) << plan.output;
    EXPECT_NE(plan.output.find("--groups dialout,video,plugdev"), std::string::npos) << plan.output;
  } else {
    EXPECT_NE(plan.output.find("group armlab exists: kept"), std::string::npos) << plan.output;
  }
  const CommandRun wrong = armlab::testing::run_command(
      armlab::testing::source_path("scripts/install-service") + " --bogus 2>&1");
  EXPECT_EQ(wrong.exit_code, 64) << wrong.output;
}

}  // namespace
