// `armlabd sim servos` as people run it: it prints the tty path, a Dynamixel client finds the
// arm's seven servos there, and SIGTERM stops it cleanly.
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <csignal>
#include <cstdio>
#include <string>

#include "armlab/dynamixel/bus.hpp"
#include "armlab/dynamixel/serial_transport.hpp"
#include "support/property.hpp"

extern char** environ;

namespace armlab::sim {
namespace {

namespace dxl = dynamixel;

struct Child {
  pid_t pid = -1;
  FILE* out = nullptr;
  Child() = default;
  Child(Child&& other) noexcept : pid(other.pid), out(other.out) {
    other.pid = -1;
    other.out = nullptr;
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child() {
    if (pid > 0) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, nullptr, 0);
    }
    if (out != nullptr) std::fclose(out);
  }
};

Child spawn_sim_servos(const std::vector<std::string>& extra) {
  int fds[2];
  EXPECT_EQ(::pipe(fds), 0);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, fds[0]);
  std::vector<std::string> args{ARMLABD_PATH, "sim", "servos", "--config",
                                armlab::testing::source_path("config")};
  args.insert(args.end(), extra.begin(), extra.end());
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  Child child;
  EXPECT_EQ(::posix_spawn(&child.pid, ARMLABD_PATH, &actions, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  ::close(fds[1]);
  child.out = ::fdopen(fds[0], "r");
  return child;
}

std::string line(FILE* f) {
  std::array<char, 512> buf{};
  if (std::fgets(buf.data(), buf.size(), f) == nullptr) return {};
  std::string s(buf.data());
  if (!s.empty() && s.back() == '\n') s.pop_back();
  return s;
}

TEST(SimServosCommand, ServesTheArmsSevenServosUntilSigterm) {
  Child child = spawn_sim_servos({"--faults", "seed=3"});
  const std::string path = line(child.out);
  ASSERT_EQ(path.rfind("/dev/pts/", 0), 0u) << "first line: " << path;
  std::string listing;
  for (std::string l = line(child.out); !l.empty() && l.find("stops") == std::string::npos; l = line(child.out)) {
    listing += l + "\n";
  }
  EXPECT_NE(listing.find("ID   3  XM430-W350  1000000 baud  reversed  shadow of ID 2"), std::string::npos) << listing;

  MonotonicClock clock;
  dxl::SerialTransport port(path, dxl::SerialOptions{}, clock);
  dxl::Bus bus(port);
  std::array<std::uint8_t, 16> ids{};
  std::array<dxl::PingReply, 16> replies{};
  ASSERT_EQ(bus.ping_all(ids, replies), 7u);
  for (std::size_t i = 0; i < 7; ++i) EXPECT_EQ(ids[i], i + 1);

  ASSERT_EQ(::kill(child.pid, SIGTERM), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child.pid, &status, 0), child.pid);
  child.pid = -1;
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_EQ(line(child.out).rfind("stopped: ", 0), 0u);
}

TEST(SimServosCommand, ABadFaultSpecIsAUsageError) {
  Child child = spawn_sim_servos({"--faults", "drop=2"});
  int status = 0;
  ASSERT_EQ(::waitpid(child.pid, &status, 0), child.pid);
  child.pid = -1;
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 64);
}

}  // namespace
}  // namespace armlab::sim
