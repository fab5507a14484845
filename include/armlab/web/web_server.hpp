#pragma once
// The daemon's HTTP endpoint (module `web`): /metrics for Prometheus, the cell's state as JSON, and
// the moves a page sends. One thread accepts; each client gets its own thread, so a slow client
// slows only itself. The server never touches the cell: it serves what the daemon last published
// and hands moves to the daemon's own thread through `WebHandlers` (docs/web.md).

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace armlab::web {

struct WebOptions {
  std::string address = "127.0.0.1";
  unsigned port = 8080;                 // 0: any free port (port() says which)
  std::string token;                    // non-empty: every POST needs "Authorization: Bearer <it>"
  std::size_t max_clients = 32;         // more at once get 503 and are closed
  std::size_t max_header_bytes = 8192;  // a bigger request head gets 431
  std::size_t max_body_bytes = 65536;   // a bigger body gets 413
  double max_requests_per_s = 50.0;     // per client, in a burst of as many; over: 429
  double idle_timeout_s = 30.0;         // a client that sends nothing this long is closed
  // The page's files (index.html and what it loads); only files under it are served. Empty: no
  // page, the API only.
  std::filesystem::path root;
  std::size_t max_file_bytes = 8u << 20;  // a bigger file under root is refused (500)
  double live_period_s = 0.1;             // how often /ws looks for a newer message to push
};

// What the routes serve; each is called on a client's thread and must not block for long.
struct WebHandlers {
  std::function<std::string()> metrics;  // GET /metrics: the Prometheus text format
  std::function<std::string()> state;    // GET /api/state: JSON
  // POST /api/command: a request as the control socket takes it (a JSON object), and its reply.
  // `peer` is the client's address, for the log.
  std::function<std::string(const std::string& body, const std::string& peer)> command;
  // POST /api/estop: straight to the controller; the reply (JSON).
  std::function<std::string(const std::string& peer)> estop;
  // GET /api/view: what the newest camera frame shows, as data the page draws over it (JSON).
  std::function<std::string()> view;
  // GET /api/camera.jpg (?depth=1 for the depth view): the newest frame, JPEG; null: none yet.
  std::function<std::shared_ptr<const std::string>(bool depth)> camera;
  // POST /api/task: a task file from the page ({"name", "yaml"}), checked and kept; the reply.
  std::function<std::string(const std::string& body, const std::string& peer)> upload;
  // WebSocket /ws: each feed's newest message, pushed whenever the feed hands a new one (the
  // pointer changes), looked at every live_period_s. Called on the client's thread.
  std::vector<std::function<std::shared_ptr<const std::string>()>> live;
};

class WebServer {
 public:
  // Binds and starts serving. Throws ArmlabError when the address or port cannot be bound (what
  // holds it, and the config key to change), or when bound off loopback without a token.
  WebServer(const WebOptions& options, WebHandlers handlers);
  ~WebServer();  // closes every client and joins the threads
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  unsigned port() const;             // the bound port
  std::string url() const;           // http://address:port/
  std::size_t clients() const;       // connected now
  std::size_t requests() const;      // answered since start
  std::size_t refused() const;       // answered 4xx/5xx since start
  std::size_t live_clients() const;  // on /ws now
  // When a client last asked for the camera (GET /api/camera.jpg or /api/view); the epoch if
  // none has. Lets the daemon skip encoding frames nobody looks at.
  std::chrono::steady_clock::time_point camera_wanted() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace armlab::web
