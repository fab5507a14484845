#pragma once
// Runs a command line through the shell as a person would, for the tests of armlabd's
// subcommands: what it printed (stdout and stderr together) and its exit code.

#include <sys/wait.h>

#include <cstdio>
#include <string>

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

}  // namespace armlab::testing
