#include "armlab/web/web_server.hpp"

#include <poll.h>
#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <chrono>
#include <list>
#include <mutex>
#include <thread>

#include "armlab/core/errors.hpp"

namespace armlab::web {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using Tcp = asio::ip::tcp;

bool is_loopback(const std::string& address) {
  if (address == "localhost" || address == "::1") return true;
  boost::system::error_code ec;
  const auto a = asio::ip::make_address(address, ec);
  return !ec && a.is_loopback();
}

namespace {

using Request = http::request<http::string_body>;
using Response = http::response<http::string_body>;

Response reply(const Request& req, http::status status, std::string body,
               const char* type = "application/json") {
  Response r{status, req.version()};
  r.set(http::field::server, "armlabd");
  r.set(http::field::content_type, type);
  r.set(http::field::cache_control, "no-store");
  r.set("X-Content-Type-Options", "nosniff");
  r.keep_alive(req.keep_alive());
  r.body() = std::move(body);
  r.prepare_payload();
  return r;
}

// {"ok": false, "error": why}, with the JSON string escaped by hand (the few characters a message
// can hold).
std::string error_json(const std::string& why) {
  std::string out = "{\"ok\":false,\"error\":\"";
  for (const char c : why) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) continue;
    out += c;
  }
  return out + "\"}";
}

// Compares without leaking where the first difference is.
bool same_secret(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

// A client's allowance: a bucket of max_requests_per_s tokens, refilled at that rate.
class RateLimit {
 public:
  explicit RateLimit(double per_s) : per_s_(per_s), tokens_(per_s) {}
  bool take() {
    const auto now = std::chrono::steady_clock::now();
    const double dt = std::chrono::duration<double>(now - last_).count();
    last_ = now;
    tokens_ = std::min(per_s_, tokens_ + dt * per_s_);
    if (tokens_ < 1.0) return false;
    tokens_ -= 1.0;
    return true;
  }

 private:
  double per_s_;
  double tokens_;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

}  // namespace

struct WebServer::Impl {
  struct Client {
    Tcp::socket socket;  // used by its own thread only; closed when the Client is destroyed
    int fd = -1;         // for shutdown() from other threads (the handle never changes meanwhile)
    std::string peer;
    std::thread thread;
    std::atomic<bool> done{false};
    explicit Client(Tcp::socket s) : socket(std::move(s)), fd(socket.native_handle()) {}
  };

  WebOptions options;
  WebHandlers handlers;
  asio::io_context io;
  Tcp::acceptor acceptor{io};
  unsigned port = 0;
  std::atomic<bool> stopping{false};
  std::atomic<std::size_t> connected{0};
  std::atomic<std::size_t> answered{0};
  std::atomic<std::size_t> refusals{0};
  std::mutex clients_mutex;
  std::list<std::unique_ptr<Client>> clients;
  std::thread accept_thread;

  void accept_loop();
  void serve(Client& c);
  Response route(const Request& req, const std::string& peer);
  void reap_finished();
};

WebServer::WebServer(const WebOptions& options, WebHandlers handlers)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.options = options;
  s.handlers = std::move(handlers);
  if (!is_loopback(options.address) && options.token.empty()) {
    throw ArmlabError("web: serving on " + options.address +
                      " needs a token (web.token in armlabd.yaml), or bind 127.0.0.1");
  }
  boost::system::error_code ec;
  const std::string host = options.address == "localhost" ? "127.0.0.1" : options.address;
  const auto address = asio::ip::make_address(host, ec);
  if (ec) {
    throw ArmlabError("web: \"" + options.address +
                      "\" is not an IP address (web.address in armlabd.yaml)");
  }
  const Tcp::endpoint endpoint(address, static_cast<unsigned short>(options.port));
  s.acceptor.open(endpoint.protocol(), ec);
  if (!ec) s.acceptor.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) s.acceptor.bind(endpoint, ec);
  if (!ec) s.acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) {
    throw ArmlabError(
        "web: cannot listen on " + options.address + ":" + std::to_string(options.port) + ": " +
        ec.message() +
        " (another program holds it? change web.port in armlabd.yaml, or web: false)");
  }
  s.port = s.acceptor.local_endpoint().port();
  s.accept_thread = std::thread([&s] { s.accept_loop(); });
}

WebServer::~WebServer() {
  Impl& s = *impl_;
  s.stopping.store(true);
  if (s.accept_thread.joinable()) s.accept_thread.join();
  std::list<std::unique_ptr<Impl::Client>> clients;
  {
    std::lock_guard lock(s.clients_mutex);
    clients.swap(s.clients);
  }
  // Unblocks a client's thread waiting in recv(); the thread then ends, and is joined below.
  for (auto& c : clients) ::shutdown(c->fd, SHUT_RDWR);
  for (auto& c : clients) {
    if (c->thread.joinable()) c->thread.join();
  }
}

unsigned WebServer::port() const {
  return impl_->port;
}
std::string WebServer::url() const {
  return "http://" + impl_->options.address + ":" + std::to_string(impl_->port) + "/";
}
std::size_t WebServer::clients() const {
  return impl_->connected.load();
}
std::size_t WebServer::requests() const {
  return impl_->answered.load();
}
std::size_t WebServer::refused() const {
  return impl_->refusals.load();
}

void WebServer::Impl::reap_finished() {
  std::list<std::unique_ptr<Client>> finished;
  {
    std::lock_guard lock(clients_mutex);
    for (auto it = clients.begin(); it != clients.end();) {
      if ((*it)->done.load()) {
        finished.push_back(std::move(*it));
        it = clients.erase(it);
      } else {
        ++it;
      }
    }
  }
  for (auto& c : finished) c->thread.join();
}

// poll() with a short timeout, so the destructor's flag is seen without closing the acceptor
// under a thread blocked in accept().
void WebServer::Impl::accept_loop() {
  while (!stopping.load()) {
    pollfd p{acceptor.native_handle(), POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) {
      reap_finished();
      continue;
    }
    boost::system::error_code ec;
    Tcp::socket socket(io);
    acceptor.accept(socket, ec);
    if (ec) continue;
    reap_finished();
    std::string peer = socket.remote_endpoint(ec).address().to_string(ec);
    if (connected.load() >= options.max_clients) {
      // Told why, then closed: the clients already here keep their threads.
      Request req;
      req.version(11);
      req.keep_alive(false);
      auto r = reply(req, http::status::service_unavailable,
                     error_json("too many clients at once (" + std::to_string(options.max_clients) +
                                "); try again later"));
      http::write(socket, r, ec);
      refusals.fetch_add(1);
      continue;
    }
    const timeval idle{static_cast<time_t>(options.idle_timeout_s),
                       static_cast<suseconds_t>(
                           (options.idle_timeout_s -
                            static_cast<double>(static_cast<time_t>(options.idle_timeout_s))) *
                           1e6)};
    ::setsockopt(socket.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &idle, sizeof idle);
    ::setsockopt(socket.native_handle(), SOL_SOCKET, SO_SNDTIMEO, &idle, sizeof idle);
    auto client = std::make_unique<Client>(std::move(socket));
    client->peer = std::move(peer);
    Client& c = *client;
    connected.fetch_add(1);
    {
      std::lock_guard lock(clients_mutex);
      clients.push_back(std::move(client));
    }
    c.thread = std::thread([this, &c] {
      serve(c);
      // The peer sees the end now; the descriptor is closed once this thread is joined, so no
      // other thread's shutdown() can reach a descriptor number reused meanwhile.
      ::shutdown(c.fd, SHUT_RDWR);
      connected.fetch_sub(1);
      c.done.store(true);
    });
  }
}

void WebServer::Impl::serve(Client& c) {
  beast::flat_buffer buffer(options.max_header_bytes + options.max_body_bytes);
  RateLimit rate(options.max_requests_per_s);
  while (!stopping.load()) {
    http::request_parser<http::string_body> parser;
    parser.header_limit(static_cast<std::uint32_t>(options.max_header_bytes));
    parser.body_limit(options.max_body_bytes);
    boost::system::error_code ec;
    http::read(c.socket, buffer, parser, ec);
    Request bare;
    bare.version(11);
    bare.keep_alive(false);
    if (ec == http::error::end_of_stream || ec == asio::error::eof ||
        ec == asio::error::connection_reset || ec == asio::error::would_block ||
        ec == asio::error::try_again || ec == asio::error::timed_out ||
        ec == asio::error::operation_aborted) {
      return;  // gone, idle too long, or the server stopping
    }
    if (ec) {
      // Answered, then closed: after a malformed request the stream's framing is lost.
      const bool big = ec == http::error::body_limit || ec == http::error::header_limit;
      const auto status = ec == http::error::body_limit     ? http::status::payload_too_large
                          : ec == http::error::header_limit ? http::status{431}
                                                            : http::status::bad_request;
      auto r = reply(
          bare, status,
          error_json(big ? "request too large: at most " +
                               std::to_string(options.max_header_bytes) + " bytes of head and " +
                               std::to_string(options.max_body_bytes) + " of body"
                         : "malformed HTTP request: " + ec.message()));
      refusals.fetch_add(1);
      http::write(c.socket, r, ec);
      return;
    }
    const Request& req = parser.get();
    Response r =
        rate.take()
            ? route(req, c.peer)
            : reply(req, http::status::too_many_requests,
                    error_json("too many requests: at most " +
                               std::to_string(static_cast<int>(options.max_requests_per_s)) +
                               " a second"));
    if (r.result_int() >= 400) refusals.fetch_add(1);
    answered.fetch_add(1);
    const bool keep = r.keep_alive();
    http::write(c.socket, r, ec);
    if (ec || !keep) return;
  }
}

Response WebServer::Impl::route(const Request& req, const std::string& peer) {
  const std::string target(req.target());
  const std::string path = target.substr(0, target.find('?'));
  const bool get = req.method() == http::verb::get || req.method() == http::verb::head;
  const bool post = req.method() == http::verb::post;
  const auto only = [&](const char* allowed) {
    Response r = reply(req, http::status::method_not_allowed,
                       error_json(std::string(to_string(req.method())) + " " + path +
                                  ": not allowed here; use " + allowed));
    r.set(http::field::allow, allowed);
    return r;
  };

  if (path == "/metrics") {
    if (!get) return only("GET");
    return reply(req, http::status::ok, handlers.metrics ? handlers.metrics() : std::string(),
                 "text/plain; version=0.0.4; charset=utf-8");
  }
  if (path == "/api/state") {
    if (!get) return only("GET");
    return reply(req, http::status::ok, handlers.state ? handlers.state() : "{}");
  }
  if (path == "/api/command" || path == "/api/estop") {
    if (!post) return only("POST");
    // A move is a POST with a JSON body: a link or a plain form from another site cannot send one
    // (a browser asks first, and this server does not answer that question).
    const std::string type(req[http::field::content_type]);
    if (type.rfind("application/json", 0) != 0) {
      return reply(req, http::status::unsupported_media_type,
                   error_json("a move needs Content-Type: application/json"));
    }
    if (!options.token.empty()) {
      const std::string auth(req[http::field::authorization]);
      const std::string want = "Bearer " + options.token;
      if (!same_secret(auth, want)) {
        Response r = reply(req, http::status::unauthorized,
                           error_json(auth.empty() ? "this move needs the token: send "
                                                     "Authorization: Bearer <web.token>"
                                                   : "wrong token"));
        r.set(http::field::www_authenticate, "Bearer");
        return r;
      }
    }
    if (path == "/api/estop") {
      return reply(req, http::status::ok,
                   handlers.estop ? handlers.estop(peer) : error_json("no controller"));
    }
    if (!handlers.command) return reply(req, http::status::service_unavailable, error_json("off"));
    return reply(req, http::status::ok, handlers.command(req.body(), peer));
  }
  if (path == "/") {
    if (!get) return only("GET");
    return reply(req, http::status::ok,
                 "armlabd: GET /metrics (Prometheus), GET /api/state (JSON), POST /api/command "
                 "and /api/estop (JSON; docs/web.md)\n",
                 "text/plain; charset=utf-8");
  }
  return reply(req, http::status::not_found, error_json("no such page: " + path));
}

}  // namespace armlab::web
