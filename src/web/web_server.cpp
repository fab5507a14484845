#include "armlab/web/web_server.hpp"

#include <poll.h>
#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <cctype>
#include <chrono>
#include <fstream>
#include <list>
#include <mutex>
#include <optional>
#include <thread>

#include "armlab/core/errors.hpp"
#include "armlab/core/paths.hpp"

namespace armlab::web {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using Tcp = asio::ip::tcp;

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

// A client's socket whose every read and write waits at most `timeout` for the socket to be
// ready, for Beast's synchronous calls. A receive timeout on the socket would not do: Asio's
// synchronous read answers the EAGAIN it causes by polling with no timeout, so an idle or stalled
// client would hold its thread (and its place among max_clients) for ever.
class PolledSocket {
 public:
  using executor_type =  // NOLINT(readability-identifier-naming): the name Beast requires
      Tcp::socket::executor_type;
  PolledSocket(Tcp::socket& socket, int timeout_ms) : socket_(socket), timeout_ms_(timeout_ms) {}
  executor_type get_executor() { return socket_.get_executor(); }
  Tcp::socket& socket() { return socket_; }

  template <class Buffers>
  std::size_t read_some(const Buffers& buffers, boost::system::error_code& ec) {
    return ready(POLLIN, ec) ? socket_.read_some(buffers, ec) : 0;
  }
  template <class Buffers>
  std::size_t read_some(const Buffers& buffers) {
    boost::system::error_code ec;
    const std::size_t n = read_some(buffers, ec);
    if (ec) throw boost::system::system_error(ec);
    return n;
  }
  template <class Buffers>
  std::size_t write_some(const Buffers& buffers, boost::system::error_code& ec) {
    return ready(POLLOUT, ec) ? socket_.write_some(buffers, ec) : 0;
  }
  template <class Buffers>
  std::size_t write_some(const Buffers& buffers) {
    boost::system::error_code ec;
    const std::size_t n = write_some(buffers, ec);
    if (ec) throw boost::system::system_error(ec);
    return n;
  }
  // A WebSocket's close ends in a teardown of the layer below.
  friend void teardown(beast::role_type role, PolledSocket& s, boost::system::error_code& ec) {
    websocket::teardown(role, s.socket_, ec);
  }

 private:
  bool ready(short events, boost::system::error_code& ec) {
    pollfd p{socket_.native_handle(), events, 0};
    const int n = ::poll(&p, 1, timeout_ms_);
    if (n > 0) return true;
    ec = n == 0 ? asio::error::timed_out
                : boost::system::error_code(errno, boost::system::system_category());
    return false;
  }
  Tcp::socket& socket_;
  int timeout_ms_;
};

// The page's own files: plain names in folders under the root, nothing hidden, nothing escaped.
bool plain_path(const std::string& rel) {
  if (rel.empty() || rel.size() > 200) return false;
  std::size_t start = 0;
  while (start <= rel.size()) {
    const std::size_t end = std::min(rel.find('/', start), rel.size());
    if (end == start || rel[start] == '.') return false;  // empty, ".", "..", ".hidden"
    for (std::size_t i = start; i < end; ++i) {
      const char c = rel[i];
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_' && c != '-')
        return false;
    }
    start = end + 1;
  }
  return true;
}

const char* content_type(const std::filesystem::path& file) {
  const std::string ext = file.extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".json" || ext == ".map") return "application/json";
  if (ext == ".png") return "image/png";
  if (ext == ".svg") return "image/svg+xml";
  return "application/octet-stream";
}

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
  std::atomic<std::size_t> live_count{0};
  std::atomic<std::chrono::steady_clock::rep> camera_asked{0};
  std::mutex clients_mutex;
  std::list<std::unique_ptr<Client>> clients;
  std::thread accept_thread;

  void accept_loop();
  void serve(Client& c);
  void serve_live(Client& c, const Request& req);
  Response route(const Request& req, const std::string& peer);
  std::optional<Response> file(const Request& req, const std::string& path) const;
  bool foreign_origin(const Request& req) const;
  void reap_finished();
  int idle_ms() const { return std::max(1, static_cast<int>(options.idle_timeout_s * 1000.0)); }
};

WebServer::WebServer(const WebOptions& options, WebHandlers handlers)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.options = options;
  s.handlers = std::move(handlers);
  if (!is_loopback_address(options.address) && options.token.size() < kMinWebTokenLength) {
    throw ArmlabError("web: serving on " + options.address + " needs a token of " +
                      std::to_string(kMinWebTokenLength) +
                      " characters or more (web.token in armlabd.yaml), or bind 127.0.0.1");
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
std::size_t WebServer::live_clients() const {
  return impl_->live_count.load();
}
std::chrono::steady_clock::time_point WebServer::camera_wanted() const {
  return std::chrono::steady_clock::time_point(
      std::chrono::steady_clock::duration(impl_->camera_asked.load()));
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
  PolledSocket stream(c.socket, idle_ms());
  beast::flat_buffer buffer(options.max_header_bytes + options.max_body_bytes);
  RateLimit rate(options.max_requests_per_s);
  while (!stopping.load()) {
    http::request_parser<http::string_body> parser;
    parser.header_limit(static_cast<std::uint32_t>(options.max_header_bytes));
    parser.body_limit(options.max_body_bytes);
    boost::system::error_code ec;
    http::read(stream, buffer, parser, ec);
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
      http::write(stream, r, ec);
      return;
    }
    const Request& req = parser.get();
    if (websocket::is_upgrade(req)) {
      const std::string target(req.target());
      if (target.substr(0, target.find('?')) == "/ws" && !foreign_origin(req) && rate.take()) {
        answered.fetch_add(1);
        serve_live(c, req);
        return;
      }
    }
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
    http::write(stream, r, ec);
    if (ec || !keep) return;
  }
}

// A page from another site may open a WebSocket here, or POST, and a browser says so in Origin:
// only this server's own page (same host and port) is let in. No Origin: not a browser's page.
bool WebServer::Impl::foreign_origin(const Request& req) const {
  const auto origin = req.find(http::field::origin);
  if (origin == req.end()) return false;
  return origin->value() != "http://" + std::string(req[http::field::host]);
}

// The live feeds over a WebSocket: each feed's newest message when it changes. What the page
// sends is read and dropped (Beast answers pings and the close there); a page that cannot keep
// up blocks only this thread, in write, for at most the send timeout.
void WebServer::Impl::serve_live(Client& c, const Request& req) {
  websocket::stream<PolledSocket> ws(c.socket, idle_ms());
  ws.set_option(websocket::stream_base::decorator(
      [](websocket::response_type& r) { r.set(http::field::server, "armlabd"); }));
  ws.read_message_max(4096);
  boost::system::error_code ec;
  ws.accept(req, ec);
  if (ec) return;
  live_count.fetch_add(1);
  std::vector<std::shared_ptr<const std::string>> sent(handlers.live.size());
  beast::flat_buffer in;
  RateLimit rate(options.max_requests_per_s);
  const int period_ms = std::max(1, static_cast<int>(options.live_period_s * 1000.0));
  while (!stopping.load() && !ec) {
    for (std::size_t i = 0; i < handlers.live.size() && !ec; ++i) {
      std::shared_ptr<const std::string> m = handlers.live[i]();
      if (!m || m == sent[i]) continue;
      ws.text(true);
      ws.write(asio::buffer(*m), ec);
      sent[i] = std::move(m);
    }
    pollfd p{c.fd, POLLIN, 0};
    if (!ec && ::poll(&p, 1, period_ms) > 0) {
      ws.read(in, ec);
      in.clear();
      if (!ec && !rate.take()) ws.close(websocket::close_code::policy_error, ec);
    }
  }
  live_count.fetch_sub(1);
  if (!stopping.load()) return;
  ws.close(websocket::close_code::going_away, ec);
}

std::optional<Response> WebServer::Impl::file(const Request& req, const std::string& path) const {
  if (options.root.empty()) return std::nullopt;
  const std::string rel = path == "/" ? "index.html" : path.substr(1);
  if (!plain_path(rel)) return std::nullopt;
  std::error_code ec;
  const auto root = std::filesystem::canonical(options.root, ec);
  if (ec) return std::nullopt;
  const auto full = std::filesystem::canonical(root / rel, ec);
  // (canonical resolves links: a link out of the root is not the page's.)
  if (ec || full.string().rfind(root.string() + "/", 0) != 0 ||
      !std::filesystem::is_regular_file(full, ec)) {
    return std::nullopt;
  }
  const auto size = std::filesystem::file_size(full, ec);
  if (ec || size > options.max_file_bytes) {
    return reply(req, http::status::internal_server_error,
                 error_json(rel + ": too large to serve (" + std::to_string(size) + " bytes)"));
  }
  std::ifstream in(full, std::ios::binary);
  std::string body(size, '\0');
  if (!in.read(body.data(), static_cast<std::streamsize>(size))) {
    return reply(req, http::status::internal_server_error, error_json(rel + ": unreadable"));
  }
  Response r = reply(req, http::status::ok, std::move(body), content_type(full));
  r.set(http::field::cache_control, "no-cache");
  return r;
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
  if (path == "/api/view" || path == "/api/camera.jpg") {
    if (!get) return only("GET");
    camera_asked.store(std::chrono::steady_clock::now().time_since_epoch().count());
    if (path == "/api/view")
      return reply(req, http::status::ok, handlers.view ? handlers.view() : "{}");
    const bool depth = target.find("depth=1") != std::string::npos;
    const std::shared_ptr<const std::string> jpeg =
        handlers.camera ? handlers.camera(depth) : nullptr;
    if (!jpeg) {
      Response r = reply(req, http::status::service_unavailable,
                         error_json("no camera frame yet: the camera starts with the page"));
      r.set(http::field::retry_after, "1");
      return r;
    }
    return reply(req, http::status::ok, *jpeg, "image/jpeg");
  }
  if (path == "/api/command" || path == "/api/estop" || path == "/api/task") {
    if (!post) return only("POST");
    if (foreign_origin(req)) {
      return reply(req, http::status::forbidden,
                   error_json("a page from " + std::string(req[http::field::origin]) +
                              " may not move this arm"));
    }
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
    const auto& handler = path == "/api/task" ? handlers.upload : handlers.command;
    if (!handler) return reply(req, http::status::service_unavailable, error_json("off"));
    return reply(req, http::status::ok, handler(req.body(), peer));
  }
  if (path == "/ws") {
    // (An upgrade let in never comes here.)
    if (foreign_origin(req)) {
      return reply(req, http::status::forbidden,
                   error_json("a page from " + std::string(req[http::field::origin]) +
                              " may not follow this arm"));
    }
    return reply(
        req, http::status::upgrade_required,
        error_json("/ws is a WebSocket: open it with new WebSocket(\"ws://host:port/ws\")"));
  }
  if (get) {
    if (std::optional<Response> r = file(req, path)) return std::move(*r);
  }
  if (path == "/") {
    if (!get) return only("GET");
    return reply(req, http::status::ok,
                 "armlabd: the page is not installed here (no web/ beside armlabd: scripts/setup "
                 "builds it). GET /metrics (Prometheus), GET /api/state (JSON), POST /api/command "
                 "and /api/estop (JSON; docs/web.md)\n",
                 "text/plain; charset=utf-8");
  }
  return reply(req, http::status::not_found, error_json("no such page: " + path));
}

}  // namespace armlab::web
