// The daemon against a hostile user (issue 9), end to end: `armlabd run` in the background and
// its socket spoken to by hand. One test per door that used to give way.

#include <grp.h>
#include <gtest/gtest.h>

#include <atomic>
#include <list>
#include <nlohmann/json.hpp>
#include <stop_token>
#include <thread>

#include "daemon_process.hpp"
#include "support/sanitized.hpp"

namespace {

namespace fs = std::filesystem;
using armlab::testing::CommandRun;
using armlab::testing::Daemon;
using armlab::testing::paced_config;
using armlab::testing::run_command;
using armlab::testing::SocketClient;
using armlab::testing::TempDir;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

json reply_of(const std::optional<std::string>& line) {
  return line ? json::parse(*line, nullptr, false) : json();
}

// Defect 2: a wrongly typed field used to abort the daemon (uncaught type_error, exit 134).
TEST(ArmlabdHardening, WronglyTypedFieldsAreRefusedByNameAndTheDaemonStaysUp) {
  TempDir dir("armlab_types");
  Daemon daemon(dir.path, paced_config(dir.path));
  ASSERT_TRUE(daemon.wait_ready(60)) << daemon.log();
  SocketClient client(daemon.socket());
  ASSERT_TRUE(client.connected());
  struct Probe {
    const char* request;
    const char* names;  // the reply's error mentions this
  };
  const Probe probes[] = {
      {R"({"command":"pose","name":5})", "\"name\" needs a string"},
      {R"({"command":5})", "\"command\" needs a string"},
      {R"({"command":"gripper","action":{"open":true}})", "\"action\" needs a string"},
      {R"({"command":"snapshot","dir":["/tmp/x"]})", "\"dir\" needs a string"},
      {R"({"command":null})", "got the null"},
      {R"({"command":"status","command":"estop"})", "duplicate key \"command\""},
      {R"({"command":"pose","nmae":"home"})", "did you mean \"name\""},
      {R"({"command":"satus"})", "did you mean \"status\""},
      {R"([1,2,3])", "one JSON object per line"},
  };
  for (const Probe& p : probes) {
    const json r = reply_of(client.ask(p.request));
    ASSERT_TRUE(r.is_object()) << p.request << ": no reply; the daemon said:\n" << daemon.log();
    EXPECT_FALSE(r.value("ok", true)) << p.request;
    EXPECT_NE(r.value("error", "").find(p.names), std::string::npos)
        << p.request << " -> " << r.dump();
  }
  // The duplicate-key e-stop was not taken either way.
  EXPECT_EQ(reply_of(client.ask(R"({"command":"status"})")).value("safety", ""), "idle");
  EXPECT_TRUE(daemon.running());
  EXPECT_EQ(daemon.terminate(), 0) << daemon.log();
}

// Defect 4: whatever was at the socket path was deleted (a non-empty folder aborted the daemon).
TEST(ArmlabdHardening, OnlyAStaleSocketIsReplacedAnythingElseAtThePathIsRefusedAndKept) {
  TempDir dir("armlab_path");
  const fs::path file = dir.path / "file";
  std::ofstream(file) << "someone's notes\n";
  const fs::path empty = dir.path / "empty";
  const fs::path full = dir.path / "full";
  fs::create_directories(empty);
  fs::create_directories(full / "inside");
  struct Case {
    fs::path path;
    const char* what;
  };
  for (const Case& c :
       {Case{file, "a regular file"}, Case{empty, "a directory"}, Case{full, "a directory"}}) {
    // `timeout`: a daemon that took the path would run on (and hold the test) instead of exiting.
    const CommandRun r = run_command("timeout -s KILL 20 " + std::string(ARMLABD_PATH) +
                                     " run --no-realtime --socket " + c.path.string());
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find(c.path.string()), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(c.what), std::string::npos) << r.output;
    EXPECT_TRUE(fs::exists(c.path)) << c.path << " was removed";
  }
  {
    std::ifstream in(file);
    std::string text;
    std::getline(in, text);
    EXPECT_EQ(text, "someone's notes");
  }
  EXPECT_TRUE(fs::exists(full / "inside"));

  // A socket left by a crash (nobody listening) is replaced.
  const fs::path stale = dir.path / "armlabd.sock";
  {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, stale.c_str(), sizeof a.sun_path - 1);
    ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a), 0);
    ::close(fd);
  }
  Daemon daemon(dir.path, paced_config(dir.path));
  ASSERT_TRUE(daemon.wait_ready(60)) << daemon.log();
  EXPECT_EQ(daemon.terminate(), 0) << daemon.log();
}

// Defect 6: out of descriptors, accept() failed with EMFILE forever and the daemon spun at 94 %
// CPU while status hung. Now the clients over the cap are refused with a message, the daemon
// stays idle, and status works as soon as clients leave.
TEST(ArmlabdHardening, OutOfDescriptorsClientsAreRefusedWithAReasonAndTheDaemonDoesNotSpin) {
  TempDir dir("armlab_fds");
  Daemon daemon(dir.path, paced_config(dir.path), /*nofile=*/64);
  ASSERT_TRUE(daemon.wait_ready(60)) << daemon.log();
  const auto cpu_share = [&] {  // of one core, over 2 s
    const double before = daemon.cpu_seconds();
    const auto t0 = Clock::now();
    std::this_thread::sleep_for(std::chrono::seconds(2));
    return (daemon.cpu_seconds() - before) / (ms_since(t0) / 1e3);
  };
  const double idle_share = cpu_share();  // the control loop and the emulated servos
  std::vector<SocketClient> idle;
  idle.reserve(80);
  for (int i = 0; i < 80; ++i) idle.emplace_back(daemon.socket(), /*nonblocking=*/true);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const double full_share = cpu_share();
  // A spinning accept loop takes whatever the machine gives it (94 % of a core when idle).
  EXPECT_LT(full_share, idle_share + 0.15)
      << "the daemon is busy while clients wait (idle: " << idle_share << ")";

  // A further client is answered at once, with why.
  SocketClient extra(daemon.socket());
  const auto asked = Clock::now();
  const json r = reply_of(extra.ask(R"({"command":"status"})", 2.0));
  EXPECT_LT(ms_since(asked), 1000.0);
  ASSERT_TRUE(r.is_object()) << "no answer while the daemon is full";
  EXPECT_FALSE(r.value("ok", true));
  const std::string why = r.value("error", "");
  EXPECT_TRUE(why.find("out of file descriptors") != std::string::npos ||
              why.find("at most") != std::string::npos)
      << why;

  idle.clear();
  EXPECT_TRUE(daemon.wait_ready(5)) << "status once the idle clients left";
  EXPECT_EQ(daemon.terminate(), 0) << daemon.log();
}

// Weakness: a listen backlog of 8 gave EAGAIN to 25 of 200 clients connecting at once.
TEST(ArmlabdHardening, TwoHundredClientsConnectingAtOnceAreAllAnsweredNoneGetsEagain) {
  TempDir dir("armlab_backlog");
  Daemon daemon(dir.path, paced_config(dir.path));
  ASSERT_TRUE(daemon.wait_ready(60)) << daemon.log();
  ::kill(daemon.pid(), SIGSTOP);  // nobody accepts while they connect: only the backlog holds them
  std::vector<SocketClient> clients;
  int eagain = 0;
  for (int i = 0; i < 200; ++i) {
    clients.emplace_back(daemon.socket(), /*nonblocking=*/true);
    if (clients.back().connect_errno() == EAGAIN) ++eagain;
  }
  ::kill(daemon.pid(), SIGCONT);
  EXPECT_EQ(eagain, 0);
  // Each gets a line: served, or refused over the cap with a reason.
  int answered = 0;
  for (SocketClient& c : clients) {
    if (!c.connected()) continue;
    c.send("{\"command\":\"status\"}\n");
  }
  for (SocketClient& c : clients) {
    if (c.connected() && reply_of(c.line(5.0)).is_object()) ++answered;
  }
  EXPECT_EQ(answered, 200);
  clients.clear();
  EXPECT_EQ(daemon.terminate(), 0) << daemon.log();
}

// Defect 7: SIGUSR1 killed `armlabd run` (exit 138); SIGHUP was a full stop with exit 0.
TEST(ArmlabdHardening, SigusrOneWritesASnapshotAndSighupIsIgnoredWithALogLine) {
  TempDir dir("armlab_signals");
  // It runs there: the snapshots go to runs/ by default, as in sim run.
  Daemon daemon(dir.path, paced_config(dir.path));
  ASSERT_TRUE(daemon.wait_ready(60)) << daemon.log();
  daemon.signal(SIGUSR1);
  const auto until = Clock::now() + std::chrono::seconds(10);
  while (Clock::now() < until && !fs::exists(dir.path / "runs" / "snapshot_000" / "truth.json")) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_TRUE(fs::exists(dir.path / "runs" / "snapshot_000" / "color.png")) << daemon.log();
  EXPECT_TRUE(daemon.running());
  daemon.signal(SIGHUP);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_TRUE(daemon.running());
  EXPECT_EQ(daemon.ctl("status").exit_code, 0);
  EXPECT_NE(daemon.log().find("snapshot written to"), std::string::npos) << daemon.log();
  EXPECT_NE(daemon.log().find("SIGHUP"), std::string::npos) << daemon.log();
  EXPECT_EQ(daemon.terminate(), 0) << daemon.log();
}

// Defect 9: a flood of bare newlines on one connection delayed another client's e-stop by 3 s.
TEST(ArmlabdHardening, AnEstopIsTakenPromptlyWhileAnotherClientFloodsNewlines) {
  TempDir dir("armlab_flood");
  Daemon daemon(dir.path, paced_config(dir.path));
  ASSERT_TRUE(daemon.wait_ready(60)) << daemon.log();
  SocketClient flooder(daemon.socket());
  std::jthread flood([&](const std::stop_token& stop) {  // joined on every way out of the test
    const std::string newlines(1 << 20, '\n');
    for (int i = 0; i < 100 && !stop.stop_requested(); ++i) {
      if (!flooder.send(newlines)) break;
    }
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  SocketClient client(daemon.socket());
  const auto sent = Clock::now();
  const json r = reply_of(client.ask(R"({"command":"estop"})", 5.0));
  const double round_trip_ms = ms_since(sent);
  flood.request_stop();
  flood.join();
  ASSERT_TRUE(r.is_object());
  EXPECT_TRUE(r.value("ok", false)) << r.dump();
  EXPECT_TRUE(r.value("taken", false)) << r.dump();
  // Three times the budgets under a sanitizer, whose daemon does the same work 3-10x slower.
  const double budget_scale = armlab::testing::unless_sanitized(1.0, 3.0);
  EXPECT_LT(r.value("latency_ms", 1e9), 50.0 * budget_scale) << r.dump();
  EXPECT_LT(round_trip_ms, 100.0 * budget_scale);
  EXPECT_EQ(reply_of(client.ask(R"({"command":"status"})")).value("safety", ""), "e-stop");
  // Empty lines are not each answered.
  EXPECT_FALSE(flooder.line(0.2).has_value());
  EXPECT_EQ(daemon.terminate(), 0) << daemon.log();
}

// Weaknesses: replies say what actually happened.
TEST(ArmlabdHardening, EnableResetAndSupersededMovesSayWhatActuallyHappened) {
  TempDir dir("armlab_replies");
  Daemon daemon(dir.path, paced_config(dir.path));
  ASSERT_TRUE(daemon.wait_ready(60)) << daemon.log();
  SocketClient c(daemon.socket());

  // Unpaced moves (first: an e-stop may leave the arm where a move faults, issue 9 defect 1):
  // the one a new move replaces is named in its reply and in status.
  const json first = reply_of(c.ask(R"({"command":"pose","name":"home"})"));
  ASSERT_TRUE(first.value("ok", false)) << first.dump();
  const json second = reply_of(c.ask(R"({"command":"pose","name":"sleep"})"));
  ASSERT_TRUE(second.value("ok", false)) << second.dump();
  EXPECT_EQ(second.value("replaces", 0U), first.value("id", 1U)) << second.dump();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const json status = reply_of(c.ask(R"({"command":"status"})"));
  EXPECT_EQ(status["moves"].value("superseded", 0U), first.value("id", 1U)) << status.dump();
  ASSERT_TRUE(daemon.wait_status("moving -> idle: move finished", 20))
      << daemon.ctl("status").output;

  // reset while disabled: refused, pointing at enable; enable then turns the torque on.
  EXPECT_EQ(reply_of(c.ask(R"({"command":"disable"})")).value("safety", ""), "disabled");
  json r = reply_of(c.ask(R"({"command":"reset"})"));
  EXPECT_FALSE(r.value("ok", true)) << r.dump();
  EXPECT_NE(r.value("error", "").find("enable"), std::string::npos) << r.dump();
  r = reply_of(c.ask(R"({"command":"enable"})"));
  EXPECT_TRUE(r.value("ok", false)) << r.dump();
  EXPECT_EQ(r.value("safety", ""), "idle") << r.dump();

  // enable while e-stopped: refused, pointing at reset; reset leaves the e-stop.
  EXPECT_TRUE(reply_of(c.ask(R"({"command":"estop"})")).value("taken", false));
  r = reply_of(c.ask(R"({"command":"enable"})"));
  EXPECT_FALSE(r.value("ok", true)) << r.dump();
  EXPECT_NE(r.value("error", "").find("reset"), std::string::npos) << r.dump();
  // A reset while the brake still runs is refused with "try again in a moment" (a loaded host
  // may take a few ticks to finish it): take that advice, for at most 2 s.
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  for (;;) {
    r = reply_of(c.ask(R"({"command":"reset"})"));
    if (r.value("ok", false) || std::chrono::steady_clock::now() > until) break;
    ASSERT_NE(r.value("error", "").find("still braking"), std::string::npos) << r.dump();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_TRUE(r.value("ok", false)) << r.dump();
  EXPECT_EQ(r.value("safety", ""), "idle") << r.dump();

  EXPECT_EQ(daemon.terminate(), 0) << daemon.log();
}

// Weaknesses: armlabctl's --json after the subcommand, and its message without permission.
TEST(ArmlabdHardening, ArmlabctlTakesJsonAfterTheSubcommandAndNamesTheGroupWhenRefused) {
  TempDir dir("armlab_ctl");
  Daemon daemon(dir.path, paced_config(dir.path));
  ASSERT_TRUE(daemon.wait_ready(60)) << daemon.log();
  const CommandRun after = daemon.ctl("status --json");
  EXPECT_EQ(after.exit_code, 0) << after.output;
  EXPECT_NE(after.output.find("\"safety\": \"idle\""), std::string::npos) << after.output;

  // As an unprivileged user (the socket is 0660, root's group).
  fs::permissions(dir.path, fs::perms::owner_all | fs::perms::group_all | fs::perms::others_read |
                                fs::perms::others_exec);
  const group* g = ::getgrgid(0);
  const CommandRun denied = run_command("setpriv --reuid=65534 --regid=65534 --clear-groups " +
                                        std::string(ARMLABCTL_PATH) + " --socket " +
                                        daemon.socket().string() + " status");
  EXPECT_EQ(denied.exit_code, 69) << denied.output;
  EXPECT_NE(denied.output.find("permission denied on " + daemon.socket().string()),
            std::string::npos)
      << denied.output;
  EXPECT_NE(denied.output.find(std::string("are you in group ") + (g ? g->gr_name : "0")),
            std::string::npos)
      << denied.output;
  EXPECT_EQ(daemon.terminate(), 0) << daemon.log();
}

// Acceptance: every probe above at once, for several seconds. The daemon stays up, answers status
// within 100 ms throughout (each round trip measured), and an e-stop sent during the floods
// reaches the controller within 50 ms of arriving.
TEST(ArmlabdHardening, UnderEveryProbeAtOnceStatusAnswersWithin100msAndAnEstopIsTakenWithin50ms) {
  TempDir dir("armlab_abuse");
  // Few descriptors: the idle clients below run it out of them (defect 6) as well as over the cap.
  Daemon daemon(dir.path, paced_config(dir.path, {"--max-clients", "60"}), /*nofile=*/64);
  ASSERT_TRUE(daemon.wait_ready(60)) << daemon.log();
  // The measuring clients connect first: the idle ones below fill the cap.
  SocketClient status_client(daemon.socket());
  SocketClient estop_client(daemon.socket());
  ASSERT_TRUE(status_client.connected() && estop_client.connected());

  // So do the probes' own connections (they would be refused over the cap otherwise).
  std::vector<SocketClient> probe_clients;
  probe_clients.reserve(5);
  for (int i = 0; i < 5; ++i) probe_clients.emplace_back(daemon.socket());
  // The budgets; three times them under a sanitizer, whose daemon does the same work 3-10x slower
  // (and the window too, for the same 60 round trips before the e-stop), and ten times the status
  // budget and the waits for a reply (the slow end, on shared cores). Its SIGUSR1 snapshot comes
  // after the window instead of at #40: the daemon renders it on its main thread, which in a Debug
  // build held every client for 2.3-4.5 s at load 9-11 (Release: 0.35-0.7 s at that load).
  const double budget_scale = armlab::testing::unless_sanitized(1.0, 3.0);
  const double status_budget_ms = armlab::testing::unless_sanitized(100.0, 1000.0);
  const double reply_wait_s = armlab::testing::unless_sanitized(1.0, 10.0);
  std::list<std::jthread> probes;  // stopped and joined on every way out of the test
  std::atomic<int> pose_replies{0};
  std::atomic<int> poses_asked{0};
  std::atomic<int> status_replies{0};
  std::atomic<int> refusals{0};
  probes.emplace_back(
      [&, &c = probe_clients[0]](const std::stop_token& stop) {  // 100 MB of bare newlines
        const std::string newlines(1 << 20, '\n');
        for (int i = 0; i < 100 && !stop.stop_requested(); ++i) {
          if (!c.send(newlines)) break;
        }
      });
  // Status lines as fast as the socket takes them, replies never read.
  probes.emplace_back([&, &c = probe_clients[1]](const std::stop_token& stop) {
    std::string lines;
    for (int i = 0; i < 1000; ++i) lines += "{\"command\":\"status\"}\n";
    while (!stop.stop_requested()) c.send(lines);  // times out while the daemon holds off
  });
  probes.emplace_back(
      [&, &c = probe_clients[2]](
          const std::stop_token& stop) {  // a status flood that does read its replies
        while (!stop.stop_requested() && c.ask(R"({"command":"status"})", reply_wait_s))
          ++status_replies;
      });
  probes.emplace_back([&, &c = probe_clients[3]](
                          const std::stop_token& stop) {  // wrong types, duplicate keys, unknown
                                                          // fields, not JSON, not objects
    const char* bad[] = {R"({"command":"pose","name":5})",
                         R"({"command":5})",
                         R"({"command":"gripper","action":{}})",
                         R"({"command":"snapshot","dir":[]})",
                         R"({"command":"status","command":"estop"})",
                         R"({"command":"pose","nmae":"home"})",
                         "{{{",
                         "[]",
                         "\"x\"",
                         "{\"command\":\"st\xff\"}"};
    for (int i = 0; !stop.stop_requested(); ++i) {
      if (!c.ask(bad[i % 10], reply_wait_s)) break;
      ++refusals;
    }
  });
  probes.emplace_back(
      [&, &c = probe_clients[4]](const std::stop_token& stop) {  // 100 unpaced home/sleep moves
        for (int i = 0; i < 100 && !stop.stop_requested(); ++i, ++poses_asked) {
          if (c.ask(i % 2 ? R"({"command":"pose","name":"sleep"})"
                          : R"({"command":"pose","name":"home"})",
                    reply_wait_s))
            ++pose_replies;
        }
      });
  probes.emplace_back([&](const std::stop_token& stop) {  // overlong lines, stalled half requests,
                                                          // clients that vanish mid-request
    while (!stop.stop_requested()) {
      {
        SocketClient c(daemon.socket());
        c.send(std::string(100 * 1024, 'x'));
      }
      {
        SocketClient c(daemon.socket());
        c.send("{\"command\":\"status\"}\n{\"comm");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  // Every probe under way (each refusal met once) before the descriptors run out, so that what
  // follows is all of them at once against a full table. (Under UBSan this also matters: its vptr
  // check opens a pipe the first time it meets a type, and reports a valid object as "invalid
  // vptr" when it cannot; docs/sanitizers.md.)
  for (const auto begun = Clock::now();
       (refusals < 10 || status_replies < 1 || pose_replies < 1) && ms_since(begun) < 20000;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_TRUE(refusals >= 10 && status_replies >= 1 && pose_replies >= 1)
      << refusals << " refusals, " << status_replies << " status and " << pose_replies
      << " pose replies in 20 s; the daemon said:\n"
      << daemon.log();
  std::vector<SocketClient> idle;  // until it is out of descriptors
  idle.reserve(60);
  for (int i = 0; i < 60; ++i) idle.emplace_back(daemon.socket(), /*nonblocking=*/true);
  SocketClient late(daemon.socket());
  const json late_reply = reply_of(late.ask(R"({"command":"status"})", 2.0));
  ASSERT_TRUE(late_reply.is_object()) << daemon.log();
  EXPECT_NE(late_reply.value("error", "").find("out of file descriptors"), std::string::npos)
      << late_reply.dump();
  SocketClient stalled(daemon.socket());
  stalled.send("{\"command\":\"sta");

  std::vector<double> round_trips_ms;
  json estop;
  double estop_round_trip_ms = -1;
  const auto start = Clock::now();
  for (int i = 0; ms_since(start) < 6000 * budget_scale; ++i) {
    if (i == 40 && !armlab::testing::kSanitized) daemon.signal(SIGUSR1);
    if (i == 50) daemon.signal(SIGHUP);
    if (i == 60) {
      const auto sent = Clock::now();
      estop = reply_of(estop_client.ask(R"({"command":"estop"})", 2.0));
      if (!estop.is_object()) estop = json::object();  // no reply in 2 s: fails below, not throws
      estop_round_trip_ms = ms_since(sent);
    }
    const auto sent = Clock::now();
    const json r = reply_of(status_client.ask(R"({"command":"status"})", 2 * reply_wait_s));
    // No reply in time (null) counts as a failed round trip, reported below with the others.
    round_trips_ms.push_back(r.is_object() && r.value("ok", false) ? ms_since(sent) : 1e9);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  // (A sanitizer build's daemon plans each move 10x slower: its 100 take longer than the window.)
  for (const auto window_end = Clock::now();
       armlab::testing::kSanitized && poses_asked < 100 && ms_since(window_end) < 120000;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  for (std::jthread& t : probes) t.request_stop();
  probes.clear();
  if (armlab::testing::kSanitized) {
    // The snapshot, still out of descriptors (at #40 in a normal build).
    daemon.signal(SIGUSR1);
    for (const auto sent = Clock::now();
         daemon.log().find("SIGUSR1: snapshot") == std::string::npos && ms_since(sent) < 60000;) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    EXPECT_NE(daemon.log().find("SIGUSR1: snapshot"), std::string::npos) << daemon.log();
  }

  ASSERT_GE(round_trips_ms.size(), 60U);
  const double worst = *std::max_element(round_trips_ms.begin(), round_trips_ms.end());
  std::printf(
      "status round trips: %zu, worst %.1f ms; estop latency %.2f ms (round trip %.1f ms); %d pose "
      "replies\n",
      round_trips_ms.size(), worst, estop.value("latency_ms", -1.0), estop_round_trip_ms,
      pose_replies.load());
  std::string slow;
  for (std::size_t i = 0; i < round_trips_ms.size(); ++i) {
    if (round_trips_ms[i] >= 50.0)
      slow += " #" + std::to_string(i) + ": " + std::to_string(round_trips_ms[i]) + " ms";
  }
  EXPECT_LT(worst, status_budget_ms)
      << "slow status round trips (SIGUSR1 at #40, SIGHUP at #50, estop at #60):" << slow;
  EXPECT_TRUE(estop.value("taken", false)) << estop.dump();
  EXPECT_LT(estop.value("latency_ms", 1e9), 50.0 * budget_scale) << estop.dump();
  const json after = reply_of(status_client.ask(R"({"command":"status"})"));
  EXPECT_EQ(after.is_object() ? after.value("safety", "") : "(no reply)", "e-stop");
  EXPECT_EQ(pose_replies.load(), 100);
  EXPECT_TRUE(daemon.running());
  // A sanitizer build's daemon stops with descriptors to spare: the threads' states are first
  // vptr-checked as the threads end, and UBSan cannot check a type without a free descriptor
  // (above). A normal build's daemon stops out of them, as it ran.
  if (armlab::testing::kSanitized) {
    idle.clear();
    bool freed = false;  // a new client answered as usual: the daemon has closed the idle ones
    for (const auto closed = Clock::now(); !freed && ms_since(closed) < 30000;) {
      SocketClient c(daemon.socket());
      freed = reply_of(c.ask(R"({"command":"status"})", reply_wait_s)).value("ok", false);
      if (!freed) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    EXPECT_TRUE(freed) << daemon.log();
  }
  EXPECT_EQ(daemon.terminate(), 0) << daemon.log();
}

}  // namespace
