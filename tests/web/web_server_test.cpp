// The HTTP endpoint over real TCP: what each route answers, and how it refuses bad paths, wrong
// methods, oversized and malformed requests, moves without the token, floods and crowds, carrying
// on for the next client each time.

#include "armlab/web/web_server.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <string>
#include <thread>
#include <vector>

#include "armlab/core/errors.hpp"
#include "armlab/core/paths.hpp"
#include "web/raw_http.hpp"

namespace armlab::web {
namespace {

// A server on a free loopback port whose handlers say what they were given.
struct Served {
  std::atomic<int> commands{0};
  std::atomic<int> estops{0};
  std::string last_body;
  std::unique_ptr<WebServer> server;

  explicit Served(WebOptions o = {}) {
    o.port = 0;
    WebHandlers h;
    h.metrics = [] { return std::string("# TYPE x counter\nx 1\n"); };
    h.state = [] { return std::string("{\"safety\":\"idle\"}"); };
    h.command = [this](const std::string& body, const std::string&) {
      ++commands;
      last_body = body;
      return std::string("{\"ok\":true}");
    };
    h.estop = [this](const std::string&) {
      ++estops;
      return std::string("{\"ok\":true}");
    };
    server = std::make_unique<WebServer>(o, std::move(h));
  }
  std::string ask(const std::string& request) const { return exchange(server->port(), request); }
};

TEST(WebServer, ServesMetricsStateAndCommandsAndKeepsTheConnectionOpen) {
  Served s;
  Connection c(s.server->port());
  ASSERT_TRUE(c.connected());
  c.send(get("/metrics"));
  const std::string metrics = c.response();
  EXPECT_EQ(status_of(metrics), 200) << metrics;
  EXPECT_NE(metrics.find("text/plain; version=0.0.4"), std::string::npos) << metrics;
  EXPECT_EQ(body_of(metrics), "# TYPE x counter\nx 1\n");
  c.send(get("/api/state"));  // the same connection: keep-alive
  const std::string state = c.response();
  EXPECT_EQ(status_of(state), 200);
  EXPECT_EQ(body_of(state), "{\"safety\":\"idle\"}");
  c.send(post("/api/command", "{\"command\":\"status\"}"));
  EXPECT_EQ(status_of(c.response()), 200);
  EXPECT_EQ(s.commands.load(), 1);
  EXPECT_EQ(s.last_body, "{\"command\":\"status\"}");
  c.send(post("/api/estop", "{}"));
  EXPECT_EQ(status_of(c.response()), 200);
  EXPECT_EQ(s.estops.load(), 1);
  EXPECT_EQ(s.server->requests(), 4u);
}

TEST(WebServer, BadPathsAndWrongMethodsAreRefusedWithWhatToDo) {
  Served s;
  for (const char* path : {"/nothing", "/../../etc/passwd", "/api/state/../../x", "/%2e%2e/"}) {
    const std::string r = s.ask(get(path));
    EXPECT_EQ(status_of(r), 404) << path << ": " << r;
    EXPECT_NE(body_of(r).find("no such page"), std::string::npos) << r;
  }
  const std::string moved_by_get = s.ask(get("/api/estop"));
  EXPECT_EQ(status_of(moved_by_get), 405) << moved_by_get;
  EXPECT_NE(moved_by_get.find("Allow: POST"), std::string::npos) << moved_by_get;
  EXPECT_EQ(status_of(s.ask(post("/metrics", "{}"))), 405);
  // A move as a plain form (what a link or another site's page can send) is not a move.
  const std::string form =
      s.ask(post("/api/command", "command=home", "Content-Type: text/plain\r\n"));
  EXPECT_EQ(status_of(form), 415) << form;
  EXPECT_EQ(s.estops.load() + s.commands.load(), 0);
}

TEST(WebServer, OversizedAndMalformedRequestsGetTheirErrorAndTheServerCarriesOn) {
  WebOptions o;
  o.max_body_bytes = 1024;
  o.max_header_bytes = 2048;
  Served s(o);
  const std::string big_body = s.ask(post("/api/command", std::string(5000, 'x')));
  EXPECT_EQ(status_of(big_body), 413) << big_body;
  EXPECT_NE(body_of(big_body).find("too large"), std::string::npos);
  const std::string big_head = s.ask(get("/metrics", "X-Pad: " + std::string(4000, 'a') + "\r\n"));
  EXPECT_EQ(status_of(big_head), 431) << big_head;
  for (const char* junk : {"HELLO\r\n\r\n", "GET / HTTP/9.9\r\n\r\n",
                           "POST /api/command HTTP/1.1\r\nContent-Length: zz\r\n\r\n"}) {
    const std::string r = s.ask(junk);
    EXPECT_EQ(status_of(r), 400) << junk << " -> " << r;
  }
  EXPECT_EQ(s.commands.load(), 0);
  EXPECT_EQ(status_of(s.ask(get("/api/state"))), 200);  // still serving
}

TEST(WebServer, WithATokenEveryMoveNeedsItAndReadsDoNot) {
  WebOptions o;
  o.token = "0123456789abcdef-lab";
  Served s(o);
  const std::string none = s.ask(post("/api/estop", "{}"));
  EXPECT_EQ(status_of(none), 401) << none;
  EXPECT_NE(body_of(none).find("Authorization: Bearer"), std::string::npos) << none;
  const std::string wrong = s.ask(post(
      "/api/command", "{}", "Content-Type: application/json\r\nAuthorization: Bearer nope\r\n"));
  EXPECT_EQ(status_of(wrong), 401) << wrong;
  EXPECT_EQ(s.estops.load() + s.commands.load(), 0);
  const std::string right = s.ask(
      post("/api/estop", "{}",
           "Content-Type: application/json\r\nAuthorization: Bearer 0123456789abcdef-lab\r\n"));
  EXPECT_EQ(status_of(right), 200) << right;
  EXPECT_EQ(s.estops.load(), 1);
  EXPECT_EQ(status_of(s.ask(get("/metrics"))), 200);
}

TEST(WebServer, OffLoopbackWithoutATokenItRefusesToStart) {
  WebOptions o;
  o.address = "0.0.0.0";
  o.port = 0;
  try {
    WebServer server(o, {});
    FAIL() << "served on 0.0.0.0 without a token";
  } catch (const ArmlabError& e) {
    EXPECT_NE(std::string(e.what()).find("web.token"), std::string::npos) << e.what();
  }
  o.token = "short";
  EXPECT_THROW(WebServer(o, {}), ArmlabError) << "a 5-character token off loopback";
  // The config's check is this same one (core/paths.hpp).
  EXPECT_TRUE(is_loopback_address("127.0.0.1"));
  EXPECT_TRUE(is_loopback_address("127.1.2.3"));
  EXPECT_TRUE(is_loopback_address("::1"));
  EXPECT_TRUE(is_loopback_address("localhost"));
  EXPECT_FALSE(is_loopback_address("0.0.0.0"));
  EXPECT_FALSE(is_loopback_address("192.168.1.20"));
  EXPECT_FALSE(is_loopback_address("127.0.0"));
  EXPECT_FALSE(is_loopback_address("127.0.0.256"));
  EXPECT_FALSE(is_loopback_address("127.0.0.1.5"));
  EXPECT_FALSE(is_loopback_address("127.0.0.1 "));
  EXPECT_FALSE(is_loopback_address(""));
}

TEST(WebServer, AnIdleOrStalledClientIsClosedAndItsPlaceFreed) {
  WebOptions o;
  o.idle_timeout_s = 0.3;
  o.max_clients = 2;
  Served s(o);
  Connection idle(s.server->port());
  Connection stalled(s.server->port());
  ASSERT_TRUE(idle.connected() && stalled.connected());
  ASSERT_TRUE(stalled.send("GET /api/state HTTP/1.1\r\nHost: loc"));  // and nothing more
  // Both places are taken: a third is told so at once.
  for (int waited = 0; s.server->clients() < 2 && waited < 100; ++waited)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(status_of(s.ask(get("/api/state"))), 503);
  // Within the timeout (and well before the 5 s the test's reads wait) each is closed: recv sees
  // the end, with no response for the half-sent request.
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(idle.response(), "");
  EXPECT_EQ(stalled.response(), "");
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(3));
  for (int waited = 0; s.server->clients() > 0 && waited < 200; ++waited)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(s.server->clients(), 0u);
  EXPECT_EQ(status_of(s.ask(get("/api/state"))), 200) << "their places are free again";
}

TEST(WebServer, APortInUseIsRefusedSayingWhichKeyToChange) {
  Served first;
  WebOptions o;
  o.port = first.server->port();
  try {
    WebServer second(o, {});
    FAIL() << "two servers on one port";
  } catch (const ArmlabError& e) {
    EXPECT_NE(std::string(e.what()).find("web.port"), std::string::npos) << e.what();
  }
}

TEST(WebServer, AFloodFromOneClientIsSlowedAndTheOthersAreServed) {
  WebOptions o;
  o.max_requests_per_s = 10;
  Served s(o);
  Connection flood(s.server->port());
  int refused = 0;
  for (int i = 0; i < 40; ++i) {
    flood.send(get("/api/state"));
    refused += status_of(flood.response()) == 429;
  }
  EXPECT_GE(refused, 25);  // the burst of 10 (and what refills while it floods) gets through
  EXPECT_EQ(status_of(s.ask(get("/api/state"))), 200);
}

TEST(WebServer, ManyClientsAtOnceEachGetAnAnswerAndOneTooManyIsToldSo) {
  WebOptions o;
  o.max_clients = 8;
  Served s(o);
  std::vector<std::unique_ptr<Connection>> held;
  for (int i = 0; i < 8; ++i) {
    held.push_back(std::make_unique<Connection>(s.server->port()));
    held.back()->send(get("/api/state"));
    EXPECT_EQ(status_of(held.back()->response()), 200) << i;
  }
  Connection extra(s.server->port());
  const std::string crowded = extra.response();
  EXPECT_EQ(status_of(crowded), 503) << crowded;
  // Every one of the eight is still served, from its own thread.
  std::vector<std::thread> threads;
  threads.reserve(held.size());
  std::atomic<int> ok{0};
  for (auto& c : held) {
    threads.emplace_back([&ok, &c] {
      for (int i = 0; i < 5; ++i) {
        c->send(get("/metrics"));
        ok += status_of(c->response()) == 200;
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(ok.load(), 40);
  held.clear();
  // Once they leave, a newcomer is let in.
  for (int i = 0; i < 50 && s.server->clients() > 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(status_of(s.ask(get("/api/state"))), 200);
}

}  // namespace
}  // namespace armlab::web
