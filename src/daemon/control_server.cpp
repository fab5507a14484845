#include "armlab/daemon/control_server.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "armlab/core/errors.hpp"

namespace armlab::daemon {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr std::size_t kMaxRequest = 64 * 1024;
constexpr std::size_t kMaxBuffered =
    2 * kMaxRequest;  // read no more until the client's lines are served
constexpr std::size_t kMaxPendingReplies =
    64 * 1024;  // serve no more until the client reads its replies
constexpr std::size_t kAcceptsPerRound = 64;
constexpr auto kAcceptPause = std::chrono::milliseconds(100);

sockaddr_un address_of(const fs::path& path) {
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  const std::string s = path.string();
  if (s.size() >= sizeof a.sun_path) {
    throw ArmlabError("control socket " + s + ": the path is longer than " +
                      std::to_string(sizeof a.sun_path - 1) +
                      " characters; give a shorter one (--socket)");
  }
  std::memcpy(a.sun_path, s.c_str(), s.size() + 1);
  return a;
}

const char* what_is(mode_t mode) {
  if (S_ISREG(mode)) return "a regular file";
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISLNK(mode)) return "a symbolic link";
  if (S_ISFIFO(mode)) return "a named pipe";
  if (S_ISCHR(mode) || S_ISBLK(mode)) return "a device";
  return "something that is not a socket";
}

// Makes way for the socket: nothing there, or a socket nobody answers on (left by a crash, then
// removed). Anything else is someone's and stays: refused with what it is.
void clear_stale_socket(const fs::path& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return;
    throw ArmlabError("control socket " + path.string() + ": cannot look at it (" +
                      std::strerror(errno) + "); choose another path with --socket");
  }
  if (!S_ISSOCK(st.st_mode)) {
    throw ArmlabError("control socket " + path.string() + ": there is " + what_is(st.st_mode) +
                      " at that path, not a socket; armlabd removes only a stale socket of its "
                      "own: move it away or "
                      "choose another path (--socket or $ARMLABD_SOCKET)");
  }
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw ArmlabError("control socket: socket(): " + std::string(std::strerror(errno)));
  const sockaddr_un a = address_of(path);
  const int rc = ::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a);
  const int err = errno;
  ::close(fd);
  if (rc == 0 || err == EAGAIN) {
    throw ArmlabError(
        "control socket " + path.string() +
        ": another armlabd is running there; stop it (systemctl stop armlabd) or use --socket");
  }
  if (err != ECONNREFUSED) {
    throw ArmlabError("control socket " + path.string() +
                      ": a socket is there and connecting to it fails (" + std::strerror(err) +
                      "), so it may not be stale; remove it by hand if no daemon uses it");
  }
  if (::unlink(path.c_str()) != 0 && errno != ENOENT) {
    throw ArmlabError("control socket " + path.string() + ": cannot remove the stale socket (" +
                      std::strerror(errno) + "); remove it by hand or use --socket");
  }
}

json error_reply(const std::string& message) {
  return {{"ok", false}, {"error", message}};
}

std::string line_of(const json& reply) {
  return reply.dump(-1, ' ', false, json::error_handler_t::replace) + "\n";
}

bool blank(std::string_view line) {
  return std::all_of(line.begin(), line.end(),
                     [](char c) { return c == ' ' || c == '\t' || c == '\r'; });
}

}  // namespace

ControlServer::ControlServer(fs::path path, ControlServerOptions options)
    : path_(std::move(path)), options_(options) {
  options_.max_clients = std::max<std::size_t>(1, options_.max_clients);
  options_.requests_per_round = std::max<std::size_t>(1, options_.requests_per_round);
  const sockaddr_un a = address_of(path_);
  clear_stale_socket(path_);
  reserve_fd_ = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  listen_fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (listen_fd_ < 0)
    throw ArmlabError("control socket: socket(): " + std::string(std::strerror(errno)));
  // The socket file takes its mode from the umask at bind(): 0660 from the start. (The umask is the
  // process's; this runs at start-up, before any other thread makes files.)
  const mode_t umask_before = ::umask(0117);
  const int bound = ::bind(listen_fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a);
  ::umask(umask_before);
  if (bound != 0 || ::listen(listen_fd_, backlog()) != 0) {
    const std::string why = std::strerror(errno);
    ::close(listen_fd_);
    if (reserve_fd_ >= 0) ::close(reserve_fd_);
    throw ArmlabError(
        "control socket " + path_.string() + ": " + why +
        " (does the folder exist and may armlabd write there? --socket chooses another path)");
  }
  if (options_.group && ::chown(path_.c_str(), static_cast<uid_t>(-1), *options_.group) != 0) {
    const std::string why = std::strerror(errno);
    ::close(listen_fd_);
    if (reserve_fd_ >= 0) ::close(reserve_fd_);
    ::unlink(path_.c_str());
    throw ArmlabError("control socket " + path_.string() + ": cannot give it group id " +
                      std::to_string(*options_.group) + " (" + why +
                      "): run armlabd as root or as a member of that group");
  }
}

ControlServer::~ControlServer() {
  for (Client& c : clients_) ::close(c.fd);
  if (reserve_fd_ >= 0) ::close(reserve_fd_);
  if (listen_fd_ >= 0) {
    ::close(listen_fd_);
    struct stat st {};
    if (::lstat(path_.c_str(), &st) == 0 && S_ISSOCK(st.st_mode)) ::unlink(path_.c_str());
  }
}

int ControlServer::backlog() const {
  return static_cast<int>(std::max<std::size_t>(256, 8 * options_.max_clients));
}

void ControlServer::refuse_client(int fd, const std::string& why) {
  ++counters_.refused_clients;
  const std::string line = line_of(error_reply(why));
  (void)!::send(fd, line.data(), line.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  ::close(fd);
}

void ControlServer::accept_clients(SteadyTime now) {
  for (std::size_t i = 0; i < kAcceptsPerRound; ++i) {
    const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) {
      if (errno == EINTR || errno == ECONNABORTED) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) return;
      ++counters_.accept_errors;
      if ((errno == EMFILE || errno == ENFILE) && reserve_fd_ >= 0) {
        // Out of descriptors: free the reserve to take the waiting client off the queue with a
        // reason, so poll() does not wake for it again and again.
        ::close(reserve_fd_);
        const int refused = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (refused >= 0) {
          refuse_client(refused, "armlabd is out of file descriptors (" +
                                     std::to_string(clients_.size()) +
                                     " clients connected): try again later, or raise LimitNOFILE");
        }
        reserve_fd_ = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
        // One per round: accept() fails at once while no descriptor is free, queue or not, and
        // poll() says when the next client waits.
        if (refused >= 0 && reserve_fd_ >= 0) return;
      }
      accept_paused_until_ = now + kAcceptPause;  // never spin on an error that does not go away
      return;
    }
    if (clients_.size() >= options_.max_clients) {
      refuse_client(
          fd,
          "armlabd serves at most " + std::to_string(options_.max_clients) +
              " clients at once and has that many: try again later (--max-clients raises the cap)");
      continue;
    }
    Client c;
    c.fd = fd;
    c.tokens = options_.request_burst;
    c.refilled = now;
    ucred cred{};
    socklen_t cred_size = sizeof cred;
    if (::getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &cred_size) == 0) {
      c.peer.uid = cred.uid;
      c.peer.gid = cred.gid;
      c.peer.pid = cred.pid;
    }
    clients_.push_back(std::move(c));
  }
}

bool ControlServer::may_read(const Client& c) const {
  return !c.eof && !c.broken && c.in.size() - c.in_pos < kMaxBuffered &&
         c.out.size() < kMaxPendingReplies;
}

void ControlServer::read_from(Client& c, SteadyTime now) {
  if (c.in_pos > 0) {
    c.in.erase(0, c.in_pos);
    c.in_pos = 0;
  }
  char buf[4096];
  std::size_t taken = 0;
  while (taken < options_.read_bytes_per_round && c.in.size() < kMaxBuffered) {
    const std::size_t want =
        std::min({sizeof buf, options_.read_bytes_per_round - taken, kMaxBuffered - c.in.size()});
    const ssize_t n = ::recv(c.fd, buf, want, 0);
    if (n == 0) {
      c.eof = true;
      return;
    }
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) c.broken = true;
      return;
    }
    c.in.append(buf, static_cast<std::size_t>(n));
    c.last_read = now;
    taken += static_cast<std::size_t>(n);
  }
}

void ControlServer::flush(Client& c) {
  std::size_t done = 0;
  while (done < c.out.size()) {
    const ssize_t n =
        ::send(c.fd, c.out.data() + done, c.out.size() - done, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) c.broken = true;
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  c.out.erase(0, done);
}

void ControlServer::reply(Client& c, const json& reply) {
  c.out += line_of(reply);
  flush(c);
}

void ControlServer::serve(Client& c, const RequestCallback& handle, SteadyTime round_end) {
  const SteadyTime now = std::chrono::steady_clock::now();
  const double refill =
      std::chrono::duration<double>(now - c.refilled).count() * options_.requests_per_second;
  c.tokens = std::min(options_.request_burst, c.tokens + refill);
  c.refilled = now;
  c.waiting = false;
  std::size_t served = 0;
  while (!c.broken) {
    const std::size_t eol = c.in.find('\n', c.in_pos);
    if (eol == std::string::npos) break;
    const std::string_view line(c.in.data() + c.in_pos, eol - c.in_pos);
    if (blank(line)) {  // free: a flood of newlines costs a scan, never a reply
      c.in_pos = eol + 1;
      continue;
    }
    if (served >= options_.requests_per_round || c.tokens < 1.0 ||
        c.out.size() >= kMaxPendingReplies || std::chrono::steady_clock::now() >= round_end) {
      c.waiting = true;
      break;
    }
    c.in_pos = eol + 1;
    c.tokens -= 1.0;
    ++served;
    ++counters_.requests;
    if (line.size() > kMaxRequest) {
      reply(c, error_reply("request too long (over 64 KiB)"));
      continue;
    }
    const Result<Request> request = parse_request(line);
    if (!request) {
      reply(c, error_reply(request.error().message));
      continue;
    }
    try {
      reply(c, handle(*request, c.last_read, c.peer));
    } catch (const std::exception& e) {
      ++counters_.handler_errors;
      reply(c, error_reply(std::string(to_string(request->command)) + ": failed inside armlabd: " +
                           e.what() + " (the daemon carries on; see its log)"));
    } catch (...) {
      ++counters_.handler_errors;
      reply(c, error_reply(std::string(to_string(request->command)) +
                           ": failed inside armlabd (the daemon carries on)"));
    }
  }
  if (c.in.size() - c.in_pos > kMaxRequest && c.in.find('\n', c.in_pos) == std::string::npos) {
    reply(c, error_reply("request too long (over 64 KiB without a newline)"));
    c.broken = true;
  }
}

bool ControlServer::poll(Duration timeout, const RequestCallback& handle, int extra_fd) {
  SteadyTime now = std::chrono::steady_clock::now();
  int ms = static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(timeout).count());
  const bool accepting = now >= accept_paused_until_;
  if (!accepting) {
    ms = std::min(ms, static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                           accept_paused_until_ - now)
                                           .count()) +
                          1);
  }
  std::vector<pollfd> fds;
  fds.reserve(clients_.size() + 2);
  fds.push_back({accepting ? listen_fd_ : -1, POLLIN, 0});
  for (const Client& c : clients_) {
    const short events =
        static_cast<short>((may_read(c) ? POLLIN : 0) | (c.out.empty() ? 0 : POLLOUT));
    fds.push_back({c.fd, events, 0});
    if (c.waiting) {
      // Lines are waiting: come back as soon as the client may be served again.
      const double wait_s = c.tokens >= 1.0 ? 0.0 : (1.0 - c.tokens) / options_.requests_per_second;
      ms = std::min(ms, static_cast<int>(wait_s * 1e3) + (wait_s > 0 ? 1 : 0));
    }
  }
  if (extra_fd >= 0) fds.push_back({extra_fd, POLLIN, 0});
  const int ready = ::poll(fds.data(), fds.size(), std::max(ms, 0));
  const bool extra = ready > 0 && extra_fd >= 0 && (fds.back().revents & POLLIN) != 0;

  now = std::chrono::steady_clock::now();
  const SteadyTime round_end = now + options_.round_budget;
  const std::size_t n = clients_.size();
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = (next_first_ + k) % n;
    Client& c = clients_[i];
    const short revents = ready > 0 ? fds[i + 1].revents : 0;
    if ((revents & POLLOUT) != 0) flush(c);
    if ((revents & (POLLIN | POLLHUP)) != 0 && may_read(c)) read_from(c, now);
    // Hung up both ways (or failed) with nothing left to read: no reply could reach it.
    if ((revents & (POLLERR | POLLNVAL)) != 0 || ((revents & POLLHUP) != 0 && !may_read(c)))
      c.broken = true;
    if (ready > 0 || c.waiting) serve(c, handle, round_end);
  }
  next_first_ = n == 0 ? 0 : (next_first_ + 1) % n;
  // Close the clients that hung up (once their replies are out) or broke.
  const auto gone = [](const Client& c) {
    return c.broken || (c.eof && !c.waiting && c.out.empty());
  };
  for (Client& c : clients_) {
    if (gone(c)) ::close(c.fd);
  }
  clients_.erase(std::remove_if(clients_.begin(), clients_.end(), gone), clients_.end());
  if (accepting && ready > 0 && (fds[0].revents & POLLIN) != 0) accept_clients(now);
  return extra;
}

}  // namespace armlab::daemon
