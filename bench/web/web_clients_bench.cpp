// Do web clients disturb the control loop? Each run starts a fresh `armlabd run` (the simulated
// cell on the real clock, the shipped config), lets N clients use its web endpoint for a window,
// reads the loop's timing from the daemon (armlabctl --json stats) and stops it. The daemon's
// quantiles count from its start, hence one daemon per run.
//   BM_WebClients/clients:N/window_s:S   N = 0 is the baseline; window_s:2 is a quick check
// A client: one keep-alive HTTP connection doing GET /api/state and GET /api/camera.jpg at 10 Hz,
// and a WebSocket on /ws read by a second thread (a blocking read cannot share the 10 Hz thread).
// ARMLABD: the daemon to run (default: the build's); ARMLABCTL: default the one beside it;
// ARMLABD_RUN_ARGS: more arguments for `armlabd run`, split at spaces (e.g. --realtime).
// Counters: wake_late_p99_us, wake_late_max_us, cycle_p99_us (since the daemon's start),
// startup_wake_late_max_us (the max before the clients started: is the max startup's?),
// overruns, bus_timeouts and rate_hz (over the window), requests (answered), errors (non-200 or no
// answer), ws_open (upgrades accepted), ws_messages. The label: the control thread's scheduling
// as the daemon reports it at exit, then each distinct failure once.

#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace fs = std::filesystem;
using Tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

std::string env_or(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? v : fallback;
}

// A stalled daemon then fails a request instead of hanging the bench (0: wait for ever).
void set_timeouts(int fd, int seconds) {
  const timeval t{seconds, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &t, sizeof t);
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &t, sizeof t);
}

// `armlabd run` in a folder of its own: a copy of the config (an edit in the tree meanwhile
// changes nothing), its socket, its log, and runs/ (the state dir defaults to the working dir's).
class Daemon {
 public:
  Daemon(const std::string& armlabd, std::string armlabctl, const std::string& extra)
      : ctl_(std::move(armlabctl)) {
    static int serial = 0;
    dir_ = fs::temp_directory_path() /
           ("armlab_web_bench_" + std::to_string(::getpid()) + "_" + std::to_string(serial++));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    fs::copy(ARMLAB_SOURCE_DIR "/config", dir_ / "config", fs::copy_options::recursive);
    const fs::path log = dir_ / "armlabd.log";
    // Port 0: the daemon binds a free port and logs it, so no other program can take it between.
    std::vector<std::string> args = {
        armlabd,           "run",   "--config",   (dir_ / "config").string(), "--socket",
        socket().string(), "--web", "127.0.0.1:0"};
    std::istringstream words(extra);
    for (std::string w; words >> w;) args.push_back(w);
    std::vector<char*> argv;
    argv.reserve(args.size() + 1);
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    posix_spawn_file_actions_addchdir_np(&actions, dir_.c_str());
    if (::posix_spawn(&pid_, armlabd.c_str(), &actions, nullptr, argv.data(), environ) != 0)
      pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
  }
  ~Daemon() {
    stop();
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  fs::path socket() const { return dir_ / "armlabd.sock"; }

  // `armlabctl --json stats` through the control socket (no load on the web endpoint); null when
  // the daemon does not answer.
  json stats() const {
    const std::string command = "timeout -s KILL 10 '" + ctl_ + "' --socket '" + socket().string() +
                                "' --json stats 2>/dev/null";
    FILE* p = ::popen(command.c_str(), "r");
    if (p == nullptr) return nullptr;
    std::string out;
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
    ::pclose(p);
    json j = json::parse(out, nullptr, false);
    return j.is_discarded() ? json(nullptr) : j;
  }

  // The web port once the loop ticks and the log names it; 0 if not within `seconds`.
  unsigned wait_ready(double seconds) {
    static const std::regex port_line(R"(web: http://127\.0\.0\.1:(\d+)/)");
    const auto until = Clock::now() + std::chrono::duration<double>(seconds);
    while (Clock::now() < until && running()) {
      std::smatch m;
      const std::string text = log();
      const json s = std::regex_search(text, m, port_line) ? stats() : json(nullptr);
      if (s.is_object() && s.value("ok", false) && s["loop"].is_object() &&
          s["loop"].value("cycles", 0.0) > 0)
        return static_cast<unsigned>(std::stoul(m[1]));
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return 0;
  }

  // SIGTERM, SIGKILL after 10 s: its exit code, or -1 if a signal ended it.
  int stop() {
    if (pid_ <= 0) return exit_code_;
    ::kill(pid_, SIGTERM);
    int status = 0;
    const auto until = Clock::now() + std::chrono::seconds(10);
    while (::waitpid(pid_, &status, WNOHANG) == 0) {
      if (Clock::now() > until) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &status, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    pid_ = -1;
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return exit_code_;
  }

  std::string log() const {
    std::ifstream in(dir_ / "armlabd.log");
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

 private:
  bool running() {
    if (pid_ <= 0) return false;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == 0) return true;
    pid_ = -1;
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return false;
  }

  std::string ctl_;
  fs::path dir_;
  pid_t pid_ = -1;
  int exit_code_ = -1;
};

// What all clients did, and each distinct failure once (a route's status, a refused upgrade).
struct Tally {
  std::atomic<std::uint64_t> requests{0}, errors{0}, ws_messages{0};
  std::atomic<int> ws_open{0};
  std::mutex mutex;
  std::set<std::string> notes;
  void note(std::string s) {
    std::lock_guard lock(mutex);
    notes.insert(std::move(s));
  }
};

Tcp::endpoint loopback(unsigned port) {
  return {asio::ip::address_v4::loopback(), static_cast<unsigned short>(port)};
}

// One keep-alive connection; after a failed exchange or a close the next request reconnects.
class HttpClient {
 public:
  explicit HttpClient(unsigned port) : port_(port) {}
  // The status, or 0 when there was no answer.
  int get(const char* target) {
    beast::error_code ec;
    if (!socket_.is_open()) {
      socket_.connect(loopback(port_), ec);
      if (ec) {
        socket_.close(ec);
        return 0;
      }
      set_timeouts(socket_.native_handle(), 5);
    }
    http::request<http::empty_body> req{http::verb::get, target, 11};
    req.set(http::field::host, "127.0.0.1");
    http::response<http::string_body> res;
    http::write(socket_, req, ec);
    if (!ec) http::read(socket_, buffer_, res, ec);
    const int status = ec ? 0 : res.result_int();
    if (ec || !res.keep_alive()) {
      socket_.close(ec);
      buffer_.clear();
    }
    return status;
  }

 private:
  unsigned port_;
  asio::io_context io_;
  Tcp::socket socket_{io_};
  beast::flat_buffer buffer_;
};

void poll_routes(unsigned port, const std::atomic<bool>& stop, Tally& tally) {
  HttpClient client(port);
  auto next = Clock::now();
  while (!stop.load()) {
    for (const char* target : {"/api/state", "/api/camera.jpg"}) {
      const int status = client.get(target);
      if (status != 0) ++tally.requests;
      if (status != 200) {
        ++tally.errors;
        tally.note(std::string(target) + " " +
                   (status != 0 ? std::to_string(status) : "no answer"));
      }
    }
    // A slow answer delays the next round rather than bursting to catch up.
    next = std::max(next + std::chrono::milliseconds(100), Clock::now());
    std::this_thread::sleep_until(next);
  }
}

// A WebSocket on /ws, read until the bench shuts its descriptor down: a blocking read has no
// other way out. The socket lives until the reader is joined, so that descriptor is never reused.
struct WsClient {
  asio::io_context io;
  websocket::stream<Tcp::socket> ws{io};
  std::atomic<int> fd{-1};
  std::thread reader;
};

void read_ws(unsigned port, const std::atomic<bool>& stop, WsClient& c, Tally& tally) {
  beast::error_code ec;
  Tcp::socket& socket = c.ws.next_layer();
  socket.connect(loopback(port), ec);
  if (ec) {
    tally.note("/ws connect: " + ec.message());
    return;
  }
  // Published before stop is read: either this sees stop or the bench sees the descriptor.
  c.fd.store(socket.native_handle());
  if (stop.load()) return;
  set_timeouts(socket.native_handle(), 5);  // the handshake only: messages may be rare
  // (Boost 1.74 fills no response when the upgrade is declined, so the note has no status.)
  c.ws.handshake("127.0.0.1:" + std::to_string(port), "/ws", ec);
  if (ec) {
    tally.note("/ws: " + ec.message());
    ::shutdown(socket.native_handle(), SHUT_RDWR);  // the daemon's thread for it ends now
    return;
  }
  set_timeouts(socket.native_handle(), 0);
  ++tally.ws_open;
  beast::flat_buffer buffer;
  for (;;) {
    c.ws.read(buffer, ec);
    if (ec) break;
    ++tally.ws_messages;
    buffer.clear();
  }
}

double at(const json& j, const char* group, const char* key, const char* sub = nullptr) {
  const json* v = &j;
  for (const char* k : {group, key, sub}) {
    if (k == nullptr) break;
    if (!v->is_object() || !v->contains(k)) return std::nan("");
    v = &(*v)[k];
  }
  return v->is_number() ? v->get<double>() : std::nan("");
}

void BM_WebClients(benchmark::State& state) {
  const auto clients = static_cast<int>(state.range(0));
  const auto window = std::chrono::seconds(state.range(1));
  const std::string armlabd = env_or("ARMLABD", ARMLABD_PATH);
  const std::string armlabctl =
      env_or("ARMLABCTL", (fs::path(armlabd).parent_path() / "armlabctl").string());
  const std::string extra = env_or("ARMLABD_RUN_ARGS", "");
  for (auto _ : state) {
    Daemon daemon(armlabd, armlabctl, extra);
    const unsigned port = daemon.wait_ready(60);
    const json before = port != 0 ? daemon.stats() : json(nullptr);
    if (!before.is_object()) {
      const std::string log = daemon.log();
      state.SkipWithError(("armlabd (" + armlabd +
                           ") exited or was not ready within 60 s; its log ends: " +
                           log.substr(log.size() > 2000 ? log.size() - 2000 : 0))
                              .c_str());
      break;
    }
    const auto start = Clock::now();
    std::atomic<bool> stop{false};
    Tally tally;
    std::vector<std::thread> pollers;
    std::vector<std::unique_ptr<WsClient>> sockets;
    for (int i = 0; i < clients; ++i) {
      pollers.emplace_back(poll_routes, port, std::cref(stop), std::ref(tally));
      auto& c = *sockets.emplace_back(std::make_unique<WsClient>());
      c.reader = std::thread(read_ws, port, std::cref(stop), std::ref(c), std::ref(tally));
    }
    std::this_thread::sleep_until(start + window);
    // Read while the clients still run: the whole window had them.
    const json after = daemon.stats();
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    stop.store(true);
    for (auto& c : sockets)
      if (const int fd = c->fd.load(); fd >= 0) ::shutdown(fd, SHUT_RDWR);
    for (auto& t : pollers) t.join();
    for (auto& c : sockets) c->reader.join();
    const int exit_code = daemon.stop();
    if (!after.is_object()) {
      state.SkipWithError("armlabd stopped answering armlabctl stats during the window");
      break;
    }

    const auto delta = [&](const char* group, const char* key) {
      return at(after, group, key) - at(before, group, key);
    };
    state.counters["wake_late_p99_us"] = at(after, "loop", "wake_late_us", "p99");
    state.counters["wake_late_max_us"] = at(after, "loop", "wake_late_us", "max");
    state.counters["startup_wake_late_max_us"] = at(before, "loop", "wake_late_us", "max");
    state.counters["cycle_p99_us"] = at(after, "loop", "cycle_us", "p99");
    state.counters["overruns"] = delta("loop", "overruns");
    state.counters["bus_timeouts"] = delta("bus", "timeouts");
    state.counters["rate_hz"] = delta("loop", "cycles") / seconds;
    state.counters["requests"] = static_cast<double>(tally.requests.load());
    state.counters["errors"] = static_cast<double>(tally.errors.load());
    state.counters["ws_open"] = tally.ws_open.load();
    state.counters["ws_messages"] = static_cast<double>(tally.ws_messages.load());
    // Whether the loop had SCHED_FIFO decides how much the web threads can delay it.
    static const std::regex loop_line(R"(realtime: control loop ([^\n]*))");
    std::smatch m;
    const std::string log = daemon.log();
    std::string label = std::regex_search(log, m, loop_line) ? "loop: " + m[1].str() : "";
    for (const std::string& n : tally.notes) label += (label.empty() ? "" : "; ") + n;
    if (exit_code != 0)
      label += (label.empty() ? "" : "; ") + ("exit " + std::to_string(exit_code));
    state.SetLabel(label);
  }
}
BENCHMARK(BM_WebClients)
    ->ArgNames({"clients", "window_s"})
    ->Args({0, 20})
    ->Args({10, 20})
    ->Args({0, 2})
    ->Args({10, 2})
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kSecond);

}  // namespace
