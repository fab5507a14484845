#include "armlab/daemon/control_server.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "armlab/core/errors.hpp"

namespace armlab::daemon {
namespace fs = std::filesystem;

namespace {

constexpr std::size_t kMaxRequest = 64 * 1024;

sockaddr_un address_of(const fs::path& path) {
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  const std::string s = path.string();
  if (s.size() >= sizeof a.sun_path) {
    throw ArmlabError("control socket " + s + ": the path is longer than " + std::to_string(sizeof a.sun_path - 1) +
                      " characters; give a shorter one (--socket)");
  }
  std::memcpy(a.sun_path, s.c_str(), s.size() + 1);
  return a;
}

// True when a daemon answers on `path` (a live socket, not one left by a crash).
bool someone_listens(const fs::path& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  const sockaddr_un a = address_of(path);
  const bool live = ::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
  ::close(fd);
  return live;
}

void write_all(int fd, const std::string& s) {
  std::size_t done = 0;
  while (done < s.size()) {
    const ssize_t n = ::send(fd, s.data() + done, s.size() - done, MSG_NOSIGNAL);
    if (n <= 0) {
      if (n < 0 && errno == EINTR) continue;
      return;  // the client went away; its descriptor is closed on the next read
    }
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace

ControlServer::ControlServer(fs::path path) : path_(std::move(path)) {
  const sockaddr_un a = address_of(path_);
  if (fs::exists(fs::symlink_status(path_))) {
    if (someone_listens(path_)) {
      throw ArmlabError("control socket " + path_.string() +
                        ": another armlabd is running there; stop it (systemctl stop armlabd) or use --socket");
    }
    fs::remove(path_);
  }
  listen_fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (listen_fd_ < 0) throw ArmlabError("control socket: socket(): " + std::string(std::strerror(errno)));
  if (::bind(listen_fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0 || ::listen(listen_fd_, 8) != 0) {
    const std::string why = std::strerror(errno);
    ::close(listen_fd_);
    throw ArmlabError("control socket " + path_.string() + ": " + why +
                      " (does the folder exist and may armlabd write there? --socket chooses another path)");
  }
  ::chmod(path_.c_str(), 0660);
}

ControlServer::~ControlServer() {
  for (Client& c : clients_) ::close(c.fd);
  if (listen_fd_ >= 0) {
    ::close(listen_fd_);
    std::error_code ec;
    fs::remove(path_, ec);
  }
}

void ControlServer::accept_clients() {
  for (;;) {
    const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) return;
    clients_.push_back({fd, {}});
  }
}

bool ControlServer::serve(Client& client, const RequestHandler& handle) {
  char buf[4096];
  for (;;) {
    const ssize_t n = ::recv(client.fd, buf, sizeof buf, 0);
    if (n == 0) return false;
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) break;
      return false;
    }
    client.in.append(buf, static_cast<std::size_t>(n));
  }
  for (std::size_t eol; (eol = client.in.find('\n')) != std::string::npos;) {
    const std::string line = client.in.substr(0, eol);
    client.in.erase(0, eol + 1);
    nlohmann::json reply;
    const nlohmann::json request = nlohmann::json::parse(line, nullptr, false);
    if (request.is_discarded() || !request.is_object()) {
      reply = {{"ok", false}, {"error", "a request is one JSON object per line, e.g. {\"command\": \"status\"}"}};
    } else {
      reply = handle(request);
    }
    write_all(client.fd, reply.dump() + "\n");
  }
  if (client.in.size() > kMaxRequest) {
    write_all(client.fd, nlohmann::json{{"ok", false}, {"error", "request too long (over 64 KiB without a newline)"}}.dump() + "\n");
    return false;
  }
  return true;
}

bool ControlServer::poll(Duration timeout, const RequestHandler& handle, int extra_fd) {
  std::vector<pollfd> fds;
  fds.push_back({listen_fd_, POLLIN, 0});
  for (const Client& c : clients_) fds.push_back({c.fd, POLLIN, 0});
  if (extra_fd >= 0) fds.push_back({extra_fd, POLLIN, 0});
  const int ms = static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(timeout).count());
  if (::poll(fds.data(), fds.size(), ms) <= 0) return false;
  const bool extra = extra_fd >= 0 && (fds.back().revents & POLLIN) != 0;
  // Serve the clients that were polled (accepting adds new ones after them).
  std::vector<Client> kept;
  for (std::size_t i = 0; i < clients_.size(); ++i) {
    Client& c = clients_[i];
    if ((fds[i + 1].revents & (POLLIN | POLLHUP | POLLERR)) != 0 && !serve(c, handle)) {
      ::close(c.fd);
      continue;
    }
    kept.push_back(std::move(c));
  }
  clients_ = std::move(kept);
  if ((fds[0].revents & POLLIN) != 0) accept_clients();
  return extra;
}

}  // namespace armlab::daemon
