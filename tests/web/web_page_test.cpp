// The server's side of the page, over real TCP: it serves the page's own files and nothing beside
// them, the camera's newest JPEG (or says there is none yet), and the live feed over a WebSocket,
// each new message once to every page following it; another site's page can neither follow the
// arm nor move it.

#include <gtest/gtest.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "armlab/web/published.hpp"
#include "armlab/web/web_server.hpp"
#include "support/temp_dir.hpp"
#include "web/raw_http.hpp"

namespace armlab::web {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using Tcp = asio::ip::tcp;

struct PageServed {
  testing::TempDir root{"armlab_web_root"};
  Published feed;  // as the daemon publishes: a new pointer per message
  Published jpeg;
  Published depth;
  std::unique_ptr<WebServer> server;

  explicit PageServed(bool with_root = true) {
    std::ofstream(root.path / "index.html") << "<!doctype html><title>armlabd</title>";
    std::ofstream(root.path / "app.js") << "console.log('hi');";
    std::filesystem::create_directories(root.path / "vendor" / "lib");
    std::ofstream(root.path / "vendor" / "lib" / "x.css") << "body {}";
    std::ofstream(root.path / ".hidden") << "secret";
    std::ofstream(root.path.parent_path() / "armlab_outside.txt") << "OUTSIDE THE ROOT";
    std::filesystem::create_symlink(root.path.parent_path() / "armlab_outside.txt",
                                    root.path / "link.js");
    WebOptions o;
    o.port = 0;
    if (with_root) o.root = root.path;
    o.live_period_s = 0.02;
    WebHandlers h;
    h.command = [](const std::string&, const std::string&) { return std::string("{\"ok\":true}"); };
    h.view = [] { return std::string("{\"sequence\":7}"); };
    h.camera = [this](bool d) { return d ? depth.get() : jpeg.get(); };
    h.live = {[this] { return feed.get(); }};
    server = std::make_unique<WebServer>(o, std::move(h));
  }
  std::string ask(const std::string& request) const { return exchange(server->port(), request); }
};

std::string header_of(const std::string& response, const std::string& name) {
  const std::size_t at = response.find("\r\n" + name + ": ");
  if (at == std::string::npos) return {};
  const std::size_t from = at + 4 + name.size();
  return response.substr(from, response.find("\r\n", from) - from);
}

// A page following /ws; a read waits at most `timeout` (nothing: no message came, and the page is
// then no longer usable: a test that sees nothing has failed).
class LiveClient {
 public:
  explicit LiveClient(unsigned port, const std::string& origin = "") : ws_(io_) {
    Tcp::resolver resolver(io_);
    asio::connect(ws_.next_layer(), resolver.resolve("127.0.0.1", std::to_string(port)));
    if (!origin.empty()) {
      ws_.set_option(websocket::stream_base::decorator(
          [origin](websocket::request_type& r) { r.set(beast::http::field::origin, origin); }));
    }
    ws_.handshake("localhost", "/ws", error_);
  }
  const boost::system::error_code& handshake_error() const { return error_; }
  std::optional<std::string> read(std::chrono::milliseconds timeout) {
    // Asynchronous, to bound the wait: the handshake may already hold the first message in its
    // buffer, so a poll() of the socket cannot say whether one waits.
    beast::flat_buffer buffer;
    std::optional<boost::system::error_code> done;
    ws_.async_read(buffer, [&](boost::system::error_code ec, std::size_t) { done = ec; });
    io_.restart();
    io_.run_for(timeout);
    if (!done) {
      ws_.next_layer().cancel();
      io_.restart();
      io_.run();
      return std::nullopt;
    }
    if (*done) return std::nullopt;
    return beast::buffers_to_string(buffer.data());
  }
  void close() {
    boost::system::error_code ec;
    ws_.close(websocket::close_code::normal, ec);
  }

 private:
  asio::io_context io_;
  websocket::stream<Tcp::socket> ws_;
  boost::system::error_code error_;
};

TEST(WebPage, ServesThePagesFilesAndNothingBesideThem) {
  PageServed s;
  const std::string index = s.ask(get("/"));
  EXPECT_EQ(status_of(index), 200) << index;
  EXPECT_EQ(header_of(index, "Content-Type"), "text/html; charset=utf-8");
  EXPECT_EQ(body_of(index), "<!doctype html><title>armlabd</title>");
  EXPECT_EQ(header_of(s.ask(get("/app.js")), "Content-Type"), "text/javascript; charset=utf-8");
  const std::string css = s.ask(get("/vendor/lib/x.css"));
  EXPECT_EQ(status_of(css), 200);
  EXPECT_EQ(body_of(css), "body {}");
  for (const char* path :
       {"/../armlab_outside.txt", "/vendor/../app.js", "/.hidden", "/link.js", "/nothing.js",
        "/vendor//lib/x.css", "/%2e%2e/armlab_outside.txt", "/vendor/lib/", "/app.js\\..\\x"}) {
    const std::string r = s.ask(get(path));
    EXPECT_EQ(status_of(r), 404) << path << ": " << r;
    EXPECT_EQ(body_of(r).find("OUTSIDE THE ROOT"), std::string::npos) << path;
    EXPECT_EQ(body_of(r).find("secret"), std::string::npos) << path;
  }
  EXPECT_EQ(status_of(s.ask(post("/app.js", "{}"))), 404) << "a file is only read";

  PageServed bare(false);
  const std::string none = bare.ask(get("/"));
  EXPECT_EQ(status_of(none), 200);
  EXPECT_NE(body_of(none).find("the page is not installed"), std::string::npos) << none;
  EXPECT_EQ(status_of(bare.ask(get("/app.js"))), 404);
}

TEST(WebPage, TheCameraIsTheNewestFrameOrSaysThereIsNoneYet) {
  PageServed s;
  EXPECT_EQ(s.server->camera_wanted().time_since_epoch().count(), 0);
  const std::string none = s.ask(get("/api/camera.jpg"));
  EXPECT_EQ(status_of(none), 503) << none;
  EXPECT_EQ(header_of(none, "Retry-After"), "1");
  EXPECT_GT(s.server->camera_wanted().time_since_epoch().count(), 0) << "the ask is seen";
  s.jpeg.set(std::string("\xff\xd8 colour", 8));
  s.depth.set(std::string("\xff\xd8 depth", 7));
  const std::string colour = s.ask(get("/api/camera.jpg?seq=3"));
  EXPECT_EQ(status_of(colour), 200);
  EXPECT_EQ(header_of(colour, "Content-Type"), "image/jpeg");
  EXPECT_EQ(body_of(colour), std::string("\xff\xd8 colour", 8));
  EXPECT_EQ(body_of(s.ask(get("/api/camera.jpg?seq=3&depth=1"))), std::string("\xff\xd8 depth", 7));
  EXPECT_EQ(body_of(s.ask(get("/api/view"))), "{\"sequence\":7}");
  EXPECT_EQ(status_of(s.ask(post("/api/camera.jpg", "{}"))), 405);
}

TEST(WebPage, TheLiveFeedPushesEachNewMessageOnceToEveryPage) {
  PageServed s;
  s.feed.set("one");
  LiveClient page(s.server->port());
  ASSERT_FALSE(page.handshake_error()) << page.handshake_error().message();
  EXPECT_EQ(page.read(std::chrono::seconds(5)), "one");
  // Unchanged, it is not sent again: the feed is looked at every 20 ms, and after 200 ms the next
  // message is the new one.
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  s.feed.set("two");
  EXPECT_EQ(page.read(std::chrono::seconds(5)), "two");
  EXPECT_EQ(s.server->live_clients(), 1u);

  // Ten pages at once each get the next message, and a plain request is still answered.
  std::vector<std::unique_ptr<LiveClient>> pages;
  for (int i = 0; i < 10; ++i) {
    pages.push_back(std::make_unique<LiveClient>(s.server->port()));
    ASSERT_FALSE(pages.back()->handshake_error());
    EXPECT_EQ(pages.back()->read(std::chrono::seconds(5)), "two");
  }
  s.feed.set("three");
  for (auto& p : pages) EXPECT_EQ(p->read(std::chrono::seconds(5)), "three");
  EXPECT_EQ(page.read(std::chrono::seconds(5)), "three");
  EXPECT_EQ(status_of(s.ask(get("/app.js"))), 200);
  EXPECT_EQ(s.server->live_clients(), 11u);
  for (auto& p : pages) p->close();
  page.close();
  for (int waited = 0; s.server->live_clients() != 0 && waited < 200; ++waited)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(s.server->live_clients(), 0u) << "a closed page's thread ends";
}

TEST(WebPage, AnotherSitesPageCanNeitherFollowTheArmNorMoveIt) {
  PageServed s;
  s.feed.set("state");
  LiveClient evil(s.server->port(), "http://evil.example");
  EXPECT_TRUE(evil.handshake_error()) << "a WebSocket from another site was let in";
  LiveClient own(s.server->port(), "http://localhost");
  EXPECT_FALSE(own.handshake_error()) << own.handshake_error().message();
  EXPECT_EQ(own.read(std::chrono::seconds(5)), "state");

  const std::string refused =
      s.ask(post("/api/command", "{\"command\":\"stop\"}",
                 "Content-Type: application/json\r\nOrigin: http://evil.example\r\n"));
  EXPECT_EQ(status_of(refused), 403) << refused;
  EXPECT_EQ(
      status_of(s.ask(post("/api/command", "{\"command\":\"stop\"}",
                           "Content-Type: application/json\r\nOrigin: http://localhost\r\n"))),
      200);
  EXPECT_EQ(status_of(s.ask(get("/ws"))), 426) << "a plain GET of the feed is told what it is";
  EXPECT_EQ(status_of(s.ask(get("/ws", "Origin: http://evil.example\r\n"))), 403);
}

}  // namespace
}  // namespace armlab::web
