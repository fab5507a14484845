#pragma once
// The daemon's control socket: a Unix stream socket where each request is one line of JSON and
// each reply one line of JSON ({"ok": true, ...} or {"ok": false, "error": "what, where, what to
// do"}). armlabctl is its client; scripts can use `socat` or any language. Several clients may be
// connected; a request larger than 64 KiB or a line that is not JSON gets an error reply, never a
// crash. The supervisor's main loop calls poll() with a timeout, so the socket, signals and the
// watchdog share one thread.
//
// Owns the listening descriptor, the clients' descriptors and the socket file (RAII: removed on
// destruction). Construction throws ArmlabError when the socket cannot be made (the message names
// the path and the errno text). Not realtime: runs on the supervisor's thread.

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "armlab/core/clock.hpp"
#include "armlab/core/paths.hpp"

namespace armlab::daemon {

using RequestHandler = std::function<nlohmann::json(const nlohmann::json& request)>;

class ControlServer {
 public:
  // Listens on `path` (a stale socket file left by a crashed daemon is replaced; a live one, with
  // a daemon answering, is refused). The file is made group-writable (0660).
  explicit ControlServer(std::filesystem::path path);
  ~ControlServer();
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;

  // Waits up to `timeout` for a connection or a request (or for `extra_fd` to become readable,
  // e.g. a signalfd; -1 for none), answers every complete request with `handle`, and returns
  // whether extra_fd is readable.
  bool poll(Duration timeout, const RequestHandler& handle, int extra_fd = -1);

  const std::filesystem::path& path() const { return path_; }
  std::size_t clients() const { return clients_.size(); }

 private:
  struct Client {
    int fd = -1;
    std::string in;
  };
  void accept_clients();
  // Reads what a client sent and answers its complete lines; false when it hung up.
  bool serve(Client& client, const RequestHandler& handle);

  std::filesystem::path path_;
  int listen_fd_ = -1;
  std::vector<Client> clients_;
};

}  // namespace armlab::daemon
