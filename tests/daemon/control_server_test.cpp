// The control server alone, with a stand-in handler (no cell): framing, fairness, the client cap,
// the descriptor reserve, the socket path, and handlers that throw.

#include "armlab/daemon/control_server.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/resource.h>

#include "armlab/core/errors.hpp"
#include "daemon_process.hpp"

namespace {

namespace fs = std::filesystem;
using armlab::ArmlabError;
using armlab::daemon::ControlServer;
using armlab::daemon::ControlServerOptions;
using armlab::daemon::Request;
using armlab::daemon::SteadyTime;
using armlab::testing::SocketClient;
using armlab::testing::TempDir;
using nlohmann::json;

json echo(const Request& r, SteadyTime, const armlab::daemon::Requester&) {
  return {{"ok", true}, {"command", armlab::daemon::to_string(r.command)}};
}

// Serves until `done` says so, at most `seconds`.
template <class Done>
void serve_until(ControlServer& server, const armlab::daemon::RequestCallback& handle, Done done,
                 double seconds = 2.0) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!done() && std::chrono::steady_clock::now() < until)
    server.poll(std::chrono::milliseconds(5), handle);
}

TEST(ControlServer, AHandlerThatThrowsGivesAnErrorReplyAndTheServerCarriesOn) {
  TempDir dir("armlab_cs_throw");
  ControlServer server(dir.path / "s.sock");
  const auto handle = [](const Request& r, SteadyTime t,
                         const armlab::daemon::Requester& by) -> json {
    if (r.command == Request::Command::kBlocks) throw std::runtime_error("the world is gone");
    return echo(r, t, by);
  };
  SocketClient c(server.path());
  c.send("{\"command\":\"blocks\"}\n{\"command\":\"status\"}\n");
  std::optional<std::string> first, second;
  serve_until(server, handle,
              [&] { return (first || (first = c.line(0))) && (second = c.line(0)); });
  ASSERT_TRUE(first && second);
  const json e = json::parse(*first);
  EXPECT_FALSE(e.value("ok", true));
  EXPECT_NE(e.value("error", "").find("blocks: failed inside armlabd: the world is gone"),
            std::string::npos)
      << *first;
  EXPECT_EQ(json::parse(*second).value("command", ""), "status");
  EXPECT_EQ(server.counters().handler_errors, 1U);
}

TEST(ControlServer, EmptyLinesCostNoReplyAndAnOverlongLineClosesTheClient) {
  TempDir dir("armlab_cs_lines");
  ControlServer server(dir.path / "s.sock");
  SocketClient c(server.path());
  c.send(std::string(100000, '\n') + " \r\n\t\n{\"command\":\"status\"}\n");
  std::optional<std::string> reply;
  serve_until(server, echo, [&] { return (reply = c.line(0)).has_value(); });
  ASSERT_TRUE(reply);
  EXPECT_EQ(json::parse(*reply).value("command", ""), "status");
  EXPECT_EQ(server.counters().requests, 1U);

  SocketClient big(server.path());
  big.send(std::string(200 * 1024, 'x'));
  std::optional<std::string> refused;
  serve_until(server, echo, [&] { return (refused = big.line(0)).has_value(); });
  ASSERT_TRUE(refused);
  EXPECT_NE(refused->find("request too long"), std::string::npos);
  serve_until(server, echo, [&] { return server.clients() == 1; });
  EXPECT_EQ(server.clients(), 1U);
}

TEST(ControlServer, ClientsAreServedRoundRobinSoAFloodDoesNotDelayAnother) {
  TempDir dir("armlab_cs_fair");
  ControlServerOptions options;
  options.requests_per_round = 4;
  options.request_burst = 1000;
  options.requests_per_second = 1e6;
  ControlServer server(dir.path / "s.sock", options);
  std::vector<Request::Command> order;
  const auto handle = [&](const Request& r, SteadyTime t, const armlab::daemon::Requester& by) {
    order.push_back(r.command);
    return echo(r, t, by);
  };
  SocketClient flood(server.path());
  SocketClient other(server.path());
  server.poll(std::chrono::milliseconds(50), handle);  // both accepted
  server.poll(std::chrono::milliseconds(5), handle);
  std::string lines;
  for (int i = 0; i < 400; ++i) lines += "{\"command\":\"status\"}\n";
  ASSERT_TRUE(flood.send(lines));
  ASSERT_TRUE(other.send("{\"command\":\"estop\"}\n"));
  std::optional<std::string> reply;
  serve_until(server, handle, [&] { return (reply = other.line(0)).has_value(); });
  ASSERT_TRUE(reply);
  const auto estop = std::find(order.begin(), order.end(), Request::Command::kEStop);
  ASSERT_NE(estop, order.end());
  // At most a round or two of the flood's requests come first.
  EXPECT_LE(estop - order.begin(), 2 * static_cast<long>(options.requests_per_round));
}

TEST(ControlServer, EachClientIsHeldToItsRate) {
  TempDir dir("armlab_cs_rate");
  ControlServerOptions options;
  options.request_burst = 10;
  options.requests_per_second = 100;
  ControlServer server(dir.path / "s.sock", options);
  SocketClient c(server.path());
  std::string lines;
  for (int i = 0; i < 200; ++i) lines += "{\"command\":\"status\"}\n";
  ASSERT_TRUE(c.send(lines));
  const auto t0 = std::chrono::steady_clock::now();
  serve_until(
      server, echo, [] { return false; }, 0.3);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // The burst, then 100 a second: far from all 200.
  EXPECT_LE(static_cast<double>(server.counters().requests), 10 + 100 * s + 2);
  EXPECT_GE(server.counters().requests, 10U);
}

TEST(ControlServer, ClientsOverTheCapGetAOneLineRefusal) {
  TempDir dir("armlab_cs_cap");
  ControlServerOptions options;
  options.max_clients = 2;
  ControlServer server(dir.path / "s.sock", options);
  EXPECT_GE(server.backlog(), 256);
  SocketClient a(server.path()), b(server.path()), c(server.path());
  std::optional<std::string> refused;
  serve_until(server, echo, [&] { return (refused = c.line(0)).has_value(); });
  ASSERT_TRUE(refused);
  EXPECT_NE(refused->find("at most 2 clients"), std::string::npos) << *refused;
  EXPECT_EQ(server.clients(), 2U);
  EXPECT_FALSE(c.line(0.1).has_value()) << "closed after the refusal";
}

TEST(ControlServer, OutOfDescriptorsAClientIsRefusedFromTheReserveAndAcceptDoesNotSpin) {
  TempDir dir("armlab_cs_fds");
  ControlServer server(dir.path / "s.sock");
  SocketClient waiting(server.path(), /*nonblocking=*/true);  // queued; accept needs a descriptor
  // A daemon has written replies before it runs out. (Under UBSan this matters: its vptr check
  // makes a pipe the first time it meets a type, here the reply writer's, and reports a false
  // "invalid vptr" when it cannot.)
  (void)nlohmann::json::object().dump();
  rlimit old{};
  ::getrlimit(RLIMIT_NOFILE, &old);
  const rlimit low{256, old.rlim_max};
  ::setrlimit(RLIMIT_NOFILE, &low);
  std::vector<int> filler;
  for (int fd; (fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC)) >= 0;) filler.push_back(fd);
  ASSERT_EQ(errno, EMFILE);

  std::size_t polls = 0;
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(300)) {
    server.poll(std::chrono::milliseconds(50), echo);
    ++polls;
  }
  for (const int fd : filler) ::close(fd);
  ::setrlimit(RLIMIT_NOFILE, &old);

  const std::optional<std::string> refused = waiting.line(1.0);
  ASSERT_TRUE(refused) << "the waiting client was never told";
  EXPECT_NE(refused->find("out of file descriptors"), std::string::npos) << *refused;
  EXPECT_LE(polls, 8U) << "poll() returned at once, again and again";
  EXPECT_EQ(server.counters().accept_errors, 1U);
  EXPECT_EQ(server.clients(), 0U);
}

TEST(ControlServer, OnlyAStaleSocketIsReplaced) {
  TempDir dir("armlab_cs_path");
  const fs::path file = dir.path / "file";
  std::ofstream(file) << "keep me";
  EXPECT_THROW(ControlServer{file}, ArmlabError);
  EXPECT_TRUE(fs::exists(file));
  fs::create_directories(dir.path / "d" / "e");
  try {
    ControlServer server(dir.path / "d");
    ADD_FAILURE() << "a directory was taken for the socket";
  } catch (const ArmlabError& e) {
    EXPECT_NE(std::string(e.what()).find("there is a directory at that path"), std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(fs::exists(dir.path / "d" / "e"));
  fs::create_symlink(file, dir.path / "link");
  EXPECT_THROW(ControlServer{dir.path / "link"}, ArmlabError);
  EXPECT_TRUE(fs::exists(file));

  const fs::path sock = dir.path / "s.sock";
  { ControlServer first(sock); }
  {
    // Left behind as by a crash: a bound socket file nobody listens on.
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, sock.c_str(), sizeof a.sun_path - 1);
    ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a), 0);
    ::close(fd);
  }
  ControlServer second(sock);
  try {
    ControlServer third(sock);
    ADD_FAILURE() << "a live socket was taken over";
  } catch (const ArmlabError& e) {
    EXPECT_NE(std::string(e.what()).find("another armlabd is running there"), std::string::npos)
        << e.what();
  }
}

}  // namespace
