#include "support/headless_browser.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <cerrno>
#include <climits>
#include <csignal>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <thread>

namespace armlab::testing {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using nlohmann::json;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

constexpr auto kStartTimeout = 15s;
constexpr auto kCommandTimeout = 15s;
constexpr auto kCloseTimeout = 3s;
constexpr auto kPollInterval = 50ms;

// A TCP socket whose blocking reads and writes give up at a deadline. SO_RCVTIMEO alone would not
// do: Asio's synchronous read answers the EAGAIN it causes with a poll() that has no timeout. So
// read_some, which Beast calls only when it needs more bytes than it has buffered, polls first.
class DeadlineSocket {
 public:
  using executor_type =  // NOLINT(readability-identifier-naming): the name Beast's streams require
      asio::ip::tcp::socket::executor_type;

  explicit DeadlineSocket(asio::io_context& io) : socket_(io) {}
  executor_type get_executor() { return socket_.get_executor(); }
  asio::ip::tcp::socket& socket() { return socket_; }
  void set_deadline(Clock::time_point deadline) { deadline_ = deadline; }
  // To chromium on this machine: refused or accepted at once, so a blocking connect cannot hang.
  void connect(int port) {
    socket_.connect({asio::ip::address_v4::loopback(), static_cast<std::uint16_t>(port)});
  }

  template <class Buffers>
  std::size_t read_some(const Buffers& buffers, beast::error_code& ec) {
    return ready(POLLIN, ec) ? socket_.read_some(buffers, ec) : 0;
  }
  template <class Buffers>
  std::size_t read_some(const Buffers& buffers) {
    beast::error_code ec;
    const std::size_t n = read_some(buffers, ec);
    if (ec) throw beast::system_error(ec);
    return n;
  }
  template <class Buffers>
  std::size_t write_some(const Buffers& buffers, beast::error_code& ec) {
    return ready(POLLOUT, ec) ? socket_.write_some(buffers, ec) : 0;
  }
  template <class Buffers>
  std::size_t write_some(const Buffers& buffers) {
    beast::error_code ec;
    const std::size_t n = write_some(buffers, ec);
    if (ec) throw beast::system_error(ec);
    return n;
  }

 private:
  bool ready(short events, beast::error_code& ec) {
    for (;;) {
      const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline_ - Clock::now());
      pollfd p{socket_.native_handle(), events, 0};
      const int r =
          ::poll(&p, 1, static_cast<int>(std::clamp<std::int64_t>(left.count(), 0, INT_MAX)));
      if (r > 0) return true;  // readable, writable, or an error or hang-up the call will report
      if (r == 0) {
        ec = beast::error::timeout;
        return false;
      }
      if (errno != EINTR) {
        ec.assign(errno, beast::system_category());
        return false;
      }
    }
  }

  asio::ip::tcp::socket socket_;
  Clock::time_point deadline_ = Clock::now();
};

// How Beast shuts a websocket on a DeadlineSocket, as it does when a read fails (found by ADL).
void teardown(beast::role_type, DeadlineSocket& s, beast::error_code& ec) {
  s.socket().shutdown(asio::ip::tcp::socket::shutdown_both, ec);
  s.socket().close(ec);
}

json get_json(int port, const std::string& target, Clock::time_point deadline) {
  asio::io_context io;
  DeadlineSocket s(io);
  s.set_deadline(deadline);
  s.connect(port);
  http::request<http::empty_body> request{http::verb::get, target, 11};
  request.set(http::field::host, "127.0.0.1:" + std::to_string(port));
  http::write(s, request);
  beast::flat_buffer buffer;
  http::response<http::string_body> response;
  http::read(s, buffer, response);
  if (response.result() != http::status::ok)
    throw std::runtime_error("GET " + target + " answered " +
                             std::to_string(response.result_int()));
  return json::parse(response.body());
}

// $CHROMIUM, or "chromium" looked up on PATH; nullopt when there is no such executable.
std::optional<std::string> find_chromium(std::string& name) {
  const char* env = std::getenv("CHROMIUM");
  name = env != nullptr && *env != '\0' ? env : "chromium";
  if (name.find('/') != std::string::npos)
    return ::access(name.c_str(), X_OK) == 0 ? std::optional(name) : std::nullopt;
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path != nullptr ? path : "/usr/bin:/bin");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    const std::string candidate = (dir.empty() ? "." : dir) + "/" + name;
    if (::access(candidate.c_str(), X_OK) == 0 && std::filesystem::is_regular_file(candidate))
      return candidate;
  }
  return std::nullopt;
}

// How the process ended, or "" while it runs; the exit is left to reap, which keeps its pid (and
// so its process group id) from being reused before the group is killed.
std::string exit_state(pid_t pid) {
  siginfo_t info{};
  if (pid <= 0 || ::waitid(P_PID, pid, &info, WEXITED | WNOHANG | WNOWAIT) != 0 ||
      info.si_pid != pid)
    return "";
  return info.si_code == CLD_EXITED
             ? "chromium exited with status " + std::to_string(info.si_status)
             : "chromium was killed by signal " + std::to_string(info.si_status);
}

// Whether a process of group `pgid` still runs. Zombies do not count: the members orphaned by the
// browser's exit are reaped by init, which may take seconds over it.
bool group_alive(pid_t pgid) {
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/proc", ec)) {
    std::ifstream in(entry.path() / "stat");
    std::string stat;
    if (!std::getline(in, stat)) continue;
    // "pid (comm) state ppid pgrp ...", where comm may hold spaces and parentheses.
    std::istringstream fields(stat.substr(stat.rfind(')') + 1));
    char state = 0;
    pid_t ppid = 0;
    pid_t pgrp = 0;
    if (fields >> state >> ppid >> pgrp && pgrp == pgid && state != 'Z') return true;
  }
  return false;
}

// Gives the browser `grace` to exit, then SIGKILLs its process group, which outlives it otherwise:
// the renderer and GPU processes are its children, not ours. Waits (for 2 s at most) until they
// have died too, so that no chromium runs once this returns.
void end_process(pid_t pid, Clock::duration grace) {
  if (pid <= 0) return;
  for (const auto until = Clock::now() + grace; exit_state(pid).empty() && Clock::now() < until;)
    std::this_thread::sleep_for(20ms);
  ::killpg(pid, SIGKILL);
  ::kill(pid, SIGKILL);
  while (::waitpid(pid, nullptr, 0) < 0 && errno == EINTR) {
  }
  for (const auto until = Clock::now() + 2s; group_alive(pid) && Clock::now() < until;)
    std::this_thread::sleep_for(10ms);
}

// The last lines of chromium's output, which say why it failed to start or crashed; without its
// complaints that there is no D-Bus, which fill the log where there is none (containers, CI).
std::string log_tail(const std::filesystem::path& log) {
  std::ifstream in(log);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line.find("dbus") == std::string::npos) lines.push_back(line);
  std::string tail;
  for (auto i = lines.size() > 6 ? lines.size() - 6 : 0; i < lines.size(); ++i)
    tail += (tail.empty() ? "" : "\n") + lines[i];
  return tail;
}

// The port chromium wrote to DevToolsActivePort ("<port>\n<browser path>"), once it has.
std::optional<int> read_port(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  if (!std::getline(in, line) || in.eof()) return std::nullopt;  // not there, or half written
  try {
    return std::stoi(line);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

// What a console argument shows as: a string as it is, other values as JSON, objects by name.
std::string describe(const json& remote_object) {
  if (const auto v = remote_object.find("value"); v != remote_object.end())
    return v->is_string() ? v->get<std::string>() : v->dump();
  for (const char* key : {"unserializableValue", "description", "type"})
    if (const auto v = remote_object.find(key); v != remote_object.end() && v->is_string())
      return v->get<std::string>();
  return remote_object.dump();
}

// Runtime.ExceptionDetails as text: "Uncaught Error: message" and the stack.
std::string exception_text(const json& details) {
  std::string text = details.value("text", std::string("exception"));
  if (const auto e = details.find("exception"); e != details.end()) text += " " + describe(*e);
  return text;
}

bool truthy(const json& v) {
  switch (v.type()) {
    case json::value_t::null:
    case json::value_t::discarded:
      return false;
    case json::value_t::boolean:
      return v.get<bool>();
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float:
      return v.get<double>() != 0.0;
    case json::value_t::string:
      return !v.get_ref<const std::string&>().empty();
    default:
      return true;  // objects and arrays, as in JavaScript
  }
}

std::string decode_base64(std::string_view text) {
  std::string out;
  out.reserve(text.size() / 4 * 3);
  std::uint32_t bits = 0;
  int count = 0;
  for (const char c : text) {
    std::uint32_t v = 0;
    if (c >= 'A' && c <= 'Z') {
      v = static_cast<std::uint32_t>(c - 'A');
    } else if (c >= 'a' && c <= 'z') {
      v = static_cast<std::uint32_t>(c - 'a' + 26);
    } else if (c >= '0' && c <= '9') {
      v = static_cast<std::uint32_t>(c - '0' + 52);
    } else if (c == '+') {
      v = 62;
    } else if (c == '/') {
      v = 63;
    } else if (c == '=') {
      break;
    } else if (c == '\n' || c == '\r' || c == ' ') {
      continue;
    } else {
      throw std::runtime_error("HeadlessBrowser: invalid base64 in a screenshot");
    }
    bits = (bits << 6) | v;
    count += 6;
    if (count >= 8) {
      count -= 8;
      out.push_back(static_cast<char>((bits >> count) & 0xFF));
    }
  }
  return out;
}

std::string shortened(const std::string& s) {
  return s.size() <= 80 ? s : s.substr(0, 77) + "...";
}

}  // namespace

struct HeadlessBrowser::Connection {
  asio::io_context io;
  websocket::stream<DeadlineSocket> ws{io};
  beast::flat_buffer buffer;
};

HeadlessBrowser::HeadlessBrowser(const std::filesystem::path& profile_dir, int width, int height)
    : log_path_(profile_dir / "chromium.log") {
  const auto deadline = Clock::now() + kStartTimeout;
  std::string name;
  const auto binary = find_chromium(name);
  if (!binary)
    throw std::runtime_error("HeadlessBrowser: " + name +
                             " not found: install it (scripts/setup) or set CHROMIUM to its path");
  std::filesystem::create_directories(profile_dir);
  const auto port_file = profile_dir / "DevToolsActivePort";
  std::filesystem::remove(port_file);

  std::vector<std::string> args = {
      *binary,
      "--headless=new",
      "--no-sandbox",
      "--user-data-dir=" + profile_dir.string(),
      "--remote-debugging-port=0",
      "--window-size=" + std::to_string(width) + "," + std::to_string(height),
  };
  // WebGL without a GPU, drawn on the CPU.
  args.insert(args.end(), {"--use-angle=swiftshader", "--enable-unsafe-swiftshader"});
  // Nothing the test did not ask for: no first-run pages, no component or field-trial downloads.
  args.insert(args.end(), {"--no-first-run", "--no-default-browser-check",
                           "--disable-background-networking", "--disable-component-update"});
  args.emplace_back("about:blank");
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  const int log = ::open(log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  const int null = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  int exec_error[2];  // close-on-exec: closed unread when the exec succeeds, errno when it fails
  if (log < 0 || null < 0 || ::pipe2(exec_error, O_CLOEXEC) != 0) {
    const std::string reason = std::strerror(errno);
    if (log >= 0) ::close(log);
    if (null >= 0) ::close(null);
    throw std::runtime_error("HeadlessBrowser: cannot open " + log_path_.string() + ": " + reason);
  }
  pid_ = ::fork();
  if (pid_ == 0) {
    // Only async-signal-safe calls between fork and exec; execvp is one here, as the path given
    // has a slash and so is not searched for.
    ::setpgid(0, 0);
    // Below the program under test: on two cores a browser rendering without a GPU would
    // otherwise take the time of the daemon's threads.
    [[maybe_unused]] const int niced = ::nice(10);
    ::dup2(null, STDIN_FILENO);
    ::dup2(log, STDOUT_FILENO);
    ::dup2(log, STDERR_FILENO);
    ::execvp(argv[0], argv.data());
    const int e = errno;
    [[maybe_unused]] const auto n = ::write(exec_error[1], &e, sizeof e);
    ::_exit(127);
  }
  const int fork_errno = errno;
  ::close(log);
  ::close(null);
  ::close(exec_error[1]);
  int e = 0;
  const bool exec_failed = pid_ > 0 && ::read(exec_error[0], &e, sizeof e) == sizeof e;
  ::close(exec_error[0]);
  if (pid_ < 0)
    throw std::runtime_error(std::string("HeadlessBrowser: fork: ") + std::strerror(fork_errno));
  ::setpgid(pid_, pid_);  // also here, so the group exists whichever process runs first
  if (exec_failed) {
    ::waitpid(pid_, nullptr, 0);
    throw std::runtime_error("HeadlessBrowser: cannot run " + *binary + ": " + std::strerror(e));
  }

  try {
    std::optional<int> port;
    while (!(port = read_port(port_file))) {
      if (!exit_state(pid_).empty()) fail("chromium quit while starting");
      if (Clock::now() > deadline) fail("chromium wrote no " + port_file.string() + " in time");
      std::this_thread::sleep_for(kPollInterval);
    }
    // The page target may be listed a moment after the port is open.
    std::string ws_url;
    while (ws_url.empty()) {
      for (const auto& target : get_json(*port, "/json/list", deadline))
        if (target.value("type", "") == "page") ws_url = target.value("webSocketDebuggerUrl", "");
      if (ws_url.empty() && Clock::now() > deadline) fail("chromium listed no page target");
      if (ws_url.empty()) std::this_thread::sleep_for(kPollInterval);
    }
    // ws://127.0.0.1:<port>/devtools/page/<id>
    const auto host_begin = ws_url.find("://");
    const auto path_begin = ws_url.find('/', host_begin == std::string::npos ? 0 : host_begin + 3);
    if (host_begin == std::string::npos || path_begin == std::string::npos)
      fail("unexpected webSocketDebuggerUrl " + ws_url);
    connection_ = std::make_unique<Connection>();
    auto& ws = connection_->ws;
    ws.next_layer().set_deadline(deadline);
    ws.next_layer().connect(*port);
    ws.read_message_max(std::size_t{256} << 20);  // a screenshot is one message
    ws.text(true);
    ws.handshake(ws_url.substr(host_begin + 3, path_begin - host_begin - 3),
                 ws_url.substr(path_begin));
    command("Page.enable", json::object(), deadline);
    command("Runtime.enable", json::object(), deadline);
    // New headless takes room for window decorations out of --window-size (the page got 457 of
    // 600 px), so the page's viewport is set to the size asked for, which screenshots have too.
    command("Emulation.setDeviceMetricsOverride",
            {{"width", width}, {"height", height}, {"deviceScaleFactor", 1}, {"mobile", false}},
            deadline);
  } catch (const beast::system_error& e) {
    const std::string message = failure(std::string("talking to chromium: ") + e.what());
    end_process(pid_, 0s);
    throw std::runtime_error(message);
  } catch (const json::exception& e) {
    const std::string message = failure(std::string("chromium's answer: ") + e.what());
    end_process(pid_, 0s);
    throw std::runtime_error(message);
  } catch (...) {
    end_process(pid_, 0s);
    throw;
  }
}

HeadlessBrowser::~HeadlessBrowser() {
  // Browser.close lets chromium end cleanly; it may drop the connection before it replies. Without
  // a connection there is no one to ask, nor a reason to wait.
  const bool asked = connection_ && broken_.empty();
  if (asked) {
    try {
      command("Browser.close", json::object(), Clock::now() + kCloseTimeout);
    } catch (const std::exception&) {
    }
  }
  connection_.reset();
  end_process(pid_, asked ? Clock::duration(kCloseTimeout) : Clock::duration::zero());
}

void HeadlessBrowser::navigate(const std::string& url, std::chrono::seconds timeout) {
  const auto deadline = Clock::now() + timeout;
  const int loads = loads_;
  const json result = command("Page.navigate", {{"url", url}}, deadline);
  if (result.contains("errorText"))
    throw std::runtime_error("HeadlessBrowser: cannot load " + url + ": " +
                             result["errorText"].get<std::string>());
  while (loads_ == loads) {
    const json message = read_message(deadline, "the load event of " + url);
    if (message.contains("method")) record_event(message);
  }
}

json HeadlessBrowser::evaluate(const std::string& expression) {
  const json result =
      command("Runtime.evaluate",
              {{"expression", expression}, {"returnByValue", true}, {"awaitPromise", true}});
  if (const auto e = result.find("exceptionDetails"); e != result.end())
    throw std::runtime_error("HeadlessBrowser: " + shortened(expression) +
                             " threw: " + exception_text(*e));
  return result.value("result", json::object()).value("value", json());
}

bool HeadlessBrowser::wait_for(const std::string& expression, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    if (truthy(evaluate(expression))) return true;
    const auto now = Clock::now();
    if (now >= deadline) return false;
    std::this_thread::sleep_for(std::min<Clock::duration>(100ms, deadline - now));
  }
}

void HeadlessBrowser::screenshot(const std::filesystem::path& png) {
  const json result = command("Page.captureScreenshot", {{"format", "png"}});
  const std::string bytes = decode_base64(result.value("data", std::string()));
  std::ofstream out(png, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out.flush()) throw std::runtime_error("HeadlessBrowser: cannot write " + png.string());
}

std::vector<std::string> HeadlessBrowser::errors() const {
  return errors_;
}

std::vector<std::string> HeadlessBrowser::console() const {
  return console_;
}

json HeadlessBrowser::command(const std::string& method, json params) {
  return command(method, std::move(params), Clock::now() + kCommandTimeout);
}

json HeadlessBrowser::command(const std::string& method, json params, Clock::time_point deadline) {
  if (!broken_.empty()) throw std::runtime_error(broken_);
  const int id = next_id_++;
  const std::string text =
      json{{"id", id}, {"method", method}, {"params", std::move(params)}}.dump();
  auto& ws = connection_->ws;
  ws.next_layer().set_deadline(deadline);
  beast::error_code ec;
  ws.write(asio::buffer(text), ec);
  if (ec) fail("sending " + method + ": " + ec.message());
  // Events that come first are recorded. No reply to an earlier command can be pending: a command
  // ends with its reply or with a failure that ends the connection.
  for (;;) {
    const json message = read_message(deadline, "the reply to " + method);
    if (message.contains("method")) {
      record_event(message);
    } else if (message.value("id", -1) == id) {
      if (const auto e = message.find("error"); e != message.end())
        throw std::runtime_error("HeadlessBrowser: " + method +
                                 " failed: " + e->value("message", e->dump()));
      return message.value("result", json::object());
    }
  }
}

json HeadlessBrowser::read_message(Clock::time_point deadline, const std::string& awaited) {
  if (!broken_.empty()) throw std::runtime_error(broken_);
  auto& c = *connection_;
  c.ws.next_layer().set_deadline(deadline);
  c.buffer.clear();
  beast::error_code ec;
  c.ws.read(c.buffer, ec);
  if (ec == beast::error::timeout) fail("timed out waiting for " + awaited);
  if (ec) fail("lost chromium waiting for " + awaited + ": " + ec.message());
  try {
    return json::parse(beast::buffers_to_string(c.buffer.data()));
  } catch (const json::exception& e) {
    fail(std::string("chromium sent a message that is not JSON: ") + e.what());
  }
}

void HeadlessBrowser::record_event(const json& message) {
  const std::string method = message.value("method", "");
  const json params = message.value("params", json::object());
  if (method == "Page.loadEventFired") {
    ++loads_;
  } else if (method == "Runtime.consoleAPICalled") {
    std::string text;
    for (const auto& arg : params.value("args", json::array()))
      text += (text.empty() ? "" : " ") + describe(arg);
    const std::string type = params.value("type", "log");
    console_.push_back(type + ": " + text);
    if (type == "error") errors_.push_back(text);
  } else if (method == "Runtime.exceptionThrown") {
    const std::string text = exception_text(params.value("exceptionDetails", json::object()));
    console_.push_back("exception: " + text);
    errors_.push_back(text);
  } else if (method == "Inspector.targetCrashed") {
    console_.emplace_back("crash: the page's renderer crashed");
    errors_.emplace_back("the page's renderer crashed");
  }
}

std::string HeadlessBrowser::failure(const std::string& what) const {
  std::string message = "HeadlessBrowser: " + what;
  if (const std::string state = exit_state(pid_); !state.empty()) message += " (" + state + ")";
  message += "; chromium's output is in " + log_path_.string();
  if (const std::string tail = log_tail(log_path_); !tail.empty()) message += ", ending:\n" + tail;
  return message;
}

void HeadlessBrowser::fail(const std::string& what) {
  broken_ = failure(what);
  throw std::runtime_error(broken_);
}

}  // namespace armlab::testing
