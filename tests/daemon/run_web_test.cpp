// The daemon's web endpoint on the simulated cell (issue 13): /metrics parses and its counters move
// while the loop runs, the state follows a move sent from the page, the page's e-stop reaches the
// controller, and a bad request is refused while the daemon carries on.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <regex>

#include "daemon_process.hpp"
#include "support/prometheus_text.hpp"
#include "web_client.hpp"

namespace {

using armlab::testing::Daemon;
using armlab::testing::http;
using armlab::testing::json_of;
using armlab::testing::TempDir;
using armlab::testing::web_port;
using nlohmann::json;

double sample(const armlab::testing::Parsed& p, const std::string& name) {
  const auto it = p.samples.find(name);
  return it == p.samples.end() ? -1.0 : it->second;
}

TEST(ArmlabdWeb, MetricsMoveTheStateFollowsAMoveFromThePageAndItsEStopStopsTheArm) {
  TempDir dir("armlab_web");
  Daemon daemon(dir.path, armlab::testing::paced_config(dir.path, {"--web", "127.0.0.1:0"}));
  ASSERT_TRUE(daemon.wait_ready(60)) << daemon.log();
  const unsigned port = web_port(daemon.log());
  ASSERT_NE(port, 0u) << daemon.log();

  // /metrics: the exposition format, and its counters move while the loop runs.
  const auto [code, first] = http(port, "GET", "/metrics");
  ASSERT_EQ(code, 200) << first;
  const auto before = armlab::testing::parse_exposition(first);
  ASSERT_TRUE(before.errors.empty()) << before.errors.front() << "\n" << first;
  EXPECT_EQ(before.types.at("armlabd_bus_reads_total"), "counter");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto after = armlab::testing::parse_exposition(http(port, "GET", "/metrics").second);
  EXPECT_GT(sample(after, "armlabd_control_ticks_total"),
            sample(before, "armlabd_control_ticks_total"));
  EXPECT_GT(sample(after, "armlabd_bus_reads_total"), sample(before, "armlabd_bus_reads_total"));
  EXPECT_GT(sample(after, "armlabd_loop_rate_hz"), 0.0);

  // A move from the page runs as one from the socket, and the state shows the joints moving.
  const json start = json_of(http(port, "GET", "/api/state").second);
  const auto [posed, reply] =
      http(port, "POST", "/api/command", R"({"command":"pose","name":"home"})");
  ASSERT_EQ(posed, 200) << reply;
  EXPECT_TRUE(json_of(reply).value("ok", false)) << reply;
  bool moved = false;
  for (int i = 0; i < 100 && !moved; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const json now = json_of(http(port, "GET", "/api/state").second);
    moved = std::abs(now["joints_deg"].value("shoulder", 0.0) -
                     start["joints_deg"].value("shoulder", 0.0)) > 5.0;
  }
  EXPECT_TRUE(moved) << http(port, "GET", "/api/state").second;
  EXPECT_NE(daemon.log().find("pose from the web page (127.0.0.1)"), std::string::npos)
      << daemon.log();

  // A request the socket would refuse is refused here too, and the daemon carries on.
  const auto [bad, why] = http(port, "POST", "/api/command", R"({"command":"fly"})");
  EXPECT_EQ(bad, 200);
  EXPECT_FALSE(json_of(why).value("ok", true)) << why;
  EXPECT_EQ(http(port, "GET", "/nowhere").first, 404);

  // Click-to-move to a point no approach reaches: refused with the reason, and no move is sent.
  const auto moves_sent = [&] {
    return json_of(http(port, "GET", "/api/state").second)
        .value("moves", json::object())
        .value("active", -1);
  };
  const int sent_before = moves_sent();
  const auto [far, refusal] =
      http(port, "POST", "/api/command", R"({"command":"move_to","point_mm":[0,900,50]})");
  EXPECT_EQ(far, 200);
  const json refused = json_of(refusal);
  EXPECT_FALSE(refused.value("ok", true)) << refusal;
  EXPECT_NE(refused.value("error", "").find("move_to (0, 900, 50) mm: out of reach"),
            std::string::npos)
      << refusal;
  EXPECT_EQ(moves_sent(), sent_before);

  // The page's e-stop goes straight to the controller.
  const auto [stopped, taken] = http(port, "POST", "/api/estop", "{}");
  ASSERT_EQ(stopped, 200) << taken;
  EXPECT_TRUE(daemon.wait_status("safety     e-stop", 5)) << daemon.ctl("status").output;
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // (the next snapshot)
  const auto last = armlab::testing::parse_exposition(http(port, "GET", "/metrics").second);
  EXPECT_EQ(sample(last, "armlabd_web_estops_total"), 1.0);
  EXPECT_GE(sample(last, "armlabd_estops_total"), 1.0);
  EXPECT_EQ(sample(last, "armlabd_safety_state{state=\"e-stop\"}"), 1.0);
  EXPECT_EQ(daemon.terminate(), 0) << daemon.log();
}

TEST(ArmlabdWeb, APortAnotherProgramHoldsIsLoggedAndTheArmRunsWithoutThePage) {
  TempDir dir("armlab_web_busy");
  std::filesystem::create_directories(dir.path / "a");
  std::filesystem::create_directories(dir.path / "b");
  Daemon first(dir.path / "a", {"--web", "127.0.0.1:0"});
  ASSERT_TRUE(first.wait_ready(60)) << first.log();
  const unsigned port = web_port(first.log());
  ASSERT_NE(port, 0u);
  Daemon second(dir.path / "b", {"--web", "127.0.0.1:" + std::to_string(port)});
  ASSERT_TRUE(second.wait_ready(60)) << second.log();
  EXPECT_NE(second.log().find("web.port"), std::string::npos) << second.log();
  EXPECT_EQ(second.ctl("status").exit_code, 0);
  EXPECT_EQ(second.terminate(), 0) << second.log();
  EXPECT_EQ(first.terminate(), 0) << first.log();
}

}  // namespace
