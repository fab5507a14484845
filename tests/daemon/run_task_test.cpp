// Tasks through the control socket, end to end (issue 15): `armlabd run` on the simulated cell,
// `armlabctl task run|status|cancel|list` and raw clients, the result record, and who may use the
// socket at all.

#include <grp.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "daemon_process.hpp"
#include "support/property.hpp"

namespace {

namespace fs = std::filesystem;
using armlab::testing::CommandRun;
using armlab::testing::Daemon;
using armlab::testing::paced_config;
using armlab::testing::SocketClient;
using armlab::testing::TempDir;
using nlohmann::json;

json ask(const Daemon& daemon, const json& request) {
  SocketClient c(daemon.socket());
  const auto reply = c.ask(request.dump(), 10.0);
  return reply ? json::parse(*reply, nullptr, false) : json();
}

// Polls task_status until its state is no longer running or cancelling, at most `seconds`.
json wait_task_end(const Daemon& daemon, double seconds) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  json t;
  while (std::chrono::steady_clock::now() < until) {
    t = ask(daemon, {{"command", "task_status"}});
    if (t.is_object() && !t.value("running", true)) return t;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  return t;
}

std::vector<json> records(const fs::path& file) {
  std::vector<json> out;
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);) out.push_back(json::parse(line));
  return out;
}

TEST(ArmlabdRunTask, ATaskFromTheSocketRunsToItsScoreAndLeavesItsRecord) {
  TempDir dir("armlab_run_task");
  Daemon daemon(dir.path, paced_config(dir.path));
  ASSERT_TRUE(daemon.wait_ready(60)) << daemon.log();

  // A task with errors is refused with its file:line:column, and nothing moves.
  const fs::path bad = dir.path / "bad.yaml";
  std::ofstream(bad) << "name: bad\nsteps:\n  - stak: {height: 3}\n";
  const CommandRun refused = daemon.ctl("task run " + bad.string());
  EXPECT_EQ(refused.exit_code, 1) << refused.output;
  EXPECT_NE(refused.output.find(bad.string() + ":3:"), std::string::npos) << refused.output;
  EXPECT_NE(refused.output.find("nothing moved"), std::string::npos) << refused.output;
  // A request without its task is the request's error.
  const json missing = ask(daemon, {{"command", "task_run"}});
  EXPECT_FALSE(missing.value("ok", true)) << missing;
  EXPECT_NE(missing.value("error", "").find("\"task\""), std::string::npos) << missing;
  EXPECT_NE(daemon.ctl("status").output.find("safety     idle"), std::string::npos);

  const CommandRun started = daemon.ctl("task run pick_n_stack");
  ASSERT_EQ(started.exit_code, 0) << started.output;
  EXPECT_NE(started.output.find("started pick_n_stack"), std::string::npos) << started.output;
  // A second client sees the progress while it runs; moves from it wait for the task.
  json seen;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < until) {
    seen = ask(daemon, {{"command", "task_status"}});
    if (seen.value("steps_begun", 0) >= 2) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_EQ(seen.value("state", ""), "running") << seen;
  EXPECT_GE(seen.value("steps_begun", 0), 2) << seen;
  EXPECT_EQ(seen.value("steps_planned", 0), 5) << seen;
  const CommandRun pose = daemon.ctl("pose home");
  EXPECT_EQ(pose.exit_code, 1) << pose.output;
  EXPECT_NE(pose.output.find("task pick_n_stack is running"), std::string::npos) << pose.output;
  const CommandRun again = daemon.ctl("task run pick_n_stack");
  EXPECT_EQ(again.exit_code, 1) << again.output;
  const json status = ask(daemon, {{"command", "status"}});
  EXPECT_EQ(status["task"].value("state", ""), "running") << status;
  EXPECT_GT(status.value("ticks", 0ULL), 0ULL) << status;

  const json ended = wait_task_end(daemon, 240);
  ASSERT_EQ(ended.value("state", ""), "done") << ended << daemon.log();
  EXPECT_EQ(ended.value("steps_begun", 0), 5) << ended;
  ASSERT_TRUE(ended.contains("result")) << ended;
  EXPECT_TRUE(ended["result"]["score"].value("success", false)) << ended;
  EXPECT_NE(daemon.ctl("task status").output.find("event succeeded"), std::string::npos);

  // Its record, with who asked; task list shows it among the recent runs.
  const std::vector<json> lines = records(dir.path / "runs" / "results.jsonl");
  ASSERT_EQ(lines.size(), 1U);
  EXPECT_EQ(lines[0].value("task", ""), "pick_n_stack");
  EXPECT_EQ(lines[0].value("outcome", ""), "done");
  EXPECT_EQ(lines[0].value("by_uid", -1), static_cast<int>(::getuid()));
  EXPECT_FALSE(lines[0]["world"].empty()) << lines[0];
  const CommandRun list = daemon.ctl("task list");
  EXPECT_NE(list.output.find("line_em_up"), std::string::npos) << list.output;
  EXPECT_NE(list.output.find("pick_n_stack   done"), std::string::npos) << list.output;
  // The camera's world model, and the loop's figures.
  const json world = ask(daemon, {{"command", "world"}});
  EXPECT_FALSE(world["blocks"].empty()) << world;  // (a stack's top hides the blocks under it)
  const json stats = ask(daemon, {{"command", "stats"}});
  EXPECT_GT(stats["loop"].value("cycles", 0ULL), 1000ULL) << stats;
  EXPECT_GT(stats["loop"].value("achieved_rate_hz", 0.0), 0.0) << stats;
  EXPECT_EQ(stats["task_runs"].value("done", 0), 1)
      << stats;  // (/metrics: armlabd_task_runs_total)
  // The socket's thread drives the cell again.
  EXPECT_EQ(daemon.ctl("pose home").exit_code, 0);
  EXPECT_NE(daemon.log().find("task_run pick_n_stack from uid " + std::to_string(::getuid())),
            std::string::npos)
      << daemon.log();
  EXPECT_EQ(daemon.terminate(), 0) << daemon.log();
}

TEST(ArmlabdRunTask, TaskCancelMidMoveBrakesTheArmAndTheRecordSaysStopped) {
  TempDir dir("armlab_run_cancel");
  Daemon daemon(dir.path, paced_config(dir.path));
  ASSERT_TRUE(daemon.wait_ready(60)) << daemon.log();
  ASSERT_EQ(daemon.ctl("task run pick_n_stack").exit_code, 0);
  // Mid-move: the stacking step (after home and unstack) under way and the arm moving.
  ASSERT_TRUE(daemon.wait_status("task       pick_n_stack: running, step 3", 90))
      << daemon.ctl("status").output;
  ASSERT_TRUE(daemon.wait_status("safety     moving", 30)) << daemon.ctl("status").output;
  const CommandRun cancel = daemon.ctl("task cancel");
  EXPECT_EQ(cancel.exit_code, 0) << cancel.output;
  const json ended = wait_task_end(daemon, 10);
  EXPECT_EQ(ended.value("state", ""), "stopped") << ended;
  const json status = ask(daemon, {{"command", "status"}});
  EXPECT_FALSE(status.value("moving", true)) << status;
  EXPECT_EQ(status.value("safety", ""), "holding") << status;
  const std::vector<json> lines = records(dir.path / "runs" / "results.jsonl");
  ASSERT_EQ(lines.size(), 1U);
  EXPECT_EQ(lines[0].value("outcome", ""), "stopped") << lines[0];
  EXPECT_NE(daemon.log().find("cancelled: the arm brakes to rest and holds"), std::string::npos)
      << daemon.log();
  // Nothing to cancel now.
  EXPECT_EQ(daemon.ctl("task cancel").exit_code, 1);
  EXPECT_EQ(daemon.terminate(), 0) << daemon.log();
}

// armlabctl status as another user (uid and gid `id`, no other groups): its exit code and what it
// said.
CommandRun ctl_as(const Daemon& daemon, unsigned id) {
  int out[2];
  if (::pipe(out) != 0) return {};
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(out[1], 1);
    ::dup2(out[1], 2);
    if (::setgroups(0, nullptr) != 0 || ::setgid(id) != 0 || ::setuid(id) != 0) ::_exit(99);
    ::execl(ARMLABCTL_PATH, ARMLABCTL_PATH, "--socket", daemon.socket().c_str(), "status",
            static_cast<char*>(nullptr));
    ::_exit(98);
  }
  ::close(out[1]);
  CommandRun r;
  char buf[4096];
  for (ssize_t n; (n = ::read(out[0], buf, sizeof buf)) > 0;) r.output.append(buf, n);
  ::close(out[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

TEST(ArmlabdRunTask, OnlyTheSocketsGroupMayConnect) {
  TempDir dir("armlab_run_group");
  fs::permissions(dir.path, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                                fs::perms::others_read | fs::perms::others_exec);
  const group* nogroup = ::getgrnam("nogroup");
  ASSERT_NE(nogroup, nullptr) << "Debian has a group nogroup";
  // The shipped config, with the socket given to nogroup.
  const fs::path config = dir.path / "grouped_config";
  fs::copy(armlab::testing::source_path("config"), config, fs::copy_options::recursive);
  std::ofstream(config / "armlabd.yaml", std::ios::app) << "\nsocket_group: nogroup\n";
  {
    Daemon daemon(dir.path, paced_config(dir.path));
    ASSERT_TRUE(daemon.wait_ready(60)) << daemon.log();
    struct stat st {};
    ASSERT_EQ(::stat(daemon.socket().c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0660U);  // the owner and its group, nobody else
    EXPECT_EQ(st.st_gid, ::getegid());
    if (::geteuid() == 0) {
      // Someone outside the group is refused by the kernel, and armlabctl says what to do.
      const CommandRun outsider = ctl_as(daemon, nogroup->gr_gid);
      EXPECT_EQ(outsider.exit_code, 69) << outsider.output;
      EXPECT_NE(outsider.output.find("permission denied"), std::string::npos) << outsider.output;
      EXPECT_NE(outsider.output.find("usermod -aG"), std::string::npos) << outsider.output;
    }
    EXPECT_EQ(daemon.terminate(), 0);
  }
  if (::geteuid() != 0) return;  // (giving the socket to another group takes root)
  Daemon daemon(dir.path, {"--config", config.string()});
  ASSERT_TRUE(daemon.wait_ready(60)) << daemon.log();
  struct stat st {};
  ASSERT_EQ(::stat(daemon.socket().c_str(), &st), 0);
  EXPECT_EQ(st.st_gid, nogroup->gr_gid);
  const CommandRun member = ctl_as(daemon, nogroup->gr_gid);
  EXPECT_EQ(member.exit_code, 0) << member.output;
  EXPECT_NE(member.output.find("safety"), std::string::npos) << member.output;
  EXPECT_EQ(daemon.terminate(), 0);
}

}  // namespace
