#pragma once
// The daemon's HTTP endpoint (module `web`): /metrics for Prometheus, the cell's state as JSON, and
// the moves a page sends. One thread accepts; each client gets its own thread, so a slow client
// slows only itself. The server never touches the cell: it serves what the daemon last published
// and hands moves to the daemon's own thread through `WebHandlers` (docs/web.md).

#include <cstddef>
#include <functional>
#include <memory>
#include <string>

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
};

class WebServer {
 public:
  // Binds and starts serving. Throws ArmlabError when the address or port cannot be bound (what
  // holds it, and the config key to change), or when bound off loopback without a token.
  WebServer(const WebOptions& options, WebHandlers handlers);
  ~WebServer();  // closes every client and joins the threads
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  unsigned port() const;         // the bound port
  std::string url() const;       // http://address:port/
  std::size_t clients() const;   // connected now
  std::size_t requests() const;  // answered since start
  std::size_t refused() const;   // answered 4xx/5xx since start

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// True for an address only this machine reaches (127.0.0.0/8, ::1, localhost).
bool is_loopback(const std::string& address);

}  // namespace armlab::web
