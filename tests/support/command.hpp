#pragma once
// Runs a command line through the shell as a person would, for the tests of armlabd's
// subcommands: what it printed (stdout and stderr together) and its exit code.

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <csignal>
#include <cstdio>
#include <string>
#include <vector>

extern char** environ;

namespace armlab::testing {

struct CommandRun {
  int exit_code = -1;  // -1: it did not exit normally (a signal)
  std::string output;
};

inline CommandRun run_command(const std::string& command_line) {
  CommandRun r;
  FILE* p = popen((command_line + " 2>&1").c_str(), "r");
  char buf[4096];
  while (p && std::fgets(buf, sizeof buf, p)) r.output += buf;
  const int status = p ? pclose(p) : -1;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// A program running in the background with its stdout on a pipe (stderr stays the test's), read a
// line at a time; SIGKILLed by the destructor if still running.
class ChildProcess {
 public:
  explicit ChildProcess(std::vector<std::string> args) {
    int fds[2];
    if (::pipe(fds) != 0) return;
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    std::vector<char*> argv;
    argv.reserve(args.size() + 1);
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (::posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
    ::close(fds[1]);
    out_ = ::fdopen(fds[0], "r");
  }
  ~ChildProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (out_ != nullptr) std::fclose(out_);
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  bool started() const { return pid_ > 0; }
  pid_t pid() const { return pid_; }
  // The next line of its stdout without the newline; empty at the end.
  std::string line() {
    std::array<char, 512> buf{};
    if (out_ == nullptr || std::fgets(buf.data(), buf.size(), out_) == nullptr) return {};
    std::string s(buf.data());
    if (!s.empty() && s.back() == '\n') s.pop_back();
    return s;
  }
  FILE* out() { return out_; }
  // Sends `sig` and waits: the exit code, or -1 when a signal ended it.
  int stop(int sig = SIGTERM) {
    if (pid_ <= 0) return -1;
    ::kill(pid_, sig);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

 private:
  pid_t pid_ = -1;
  FILE* out_ = nullptr;
};

}  // namespace armlab::testing
