#pragma once
// The daemon's control socket: a Unix stream socket where each request is one line of JSON and
// each reply one line of JSON ({"ok": true, ...} or {"ok": false, "error": "what, where, what to
// do"}). armlabctl is its client; scripts can use `socat` or any language. The supervisor's main
// loop calls poll() with a timeout, so the socket, signals and the watchdog share one thread.
//
// Hostile or broken clients cannot take it down or starve the others:
//   - every line is checked field by field (daemon/request.hpp) before the handler sees it; a
//     handler that throws gives an error reply, the server carries on;
//   - clients are served round-robin, a bounded number of requests and bytes each per round, at a
//     bounded rate each (excess lines wait in a bounded buffer, then in the kernel's); empty lines
//     cost nothing; a line over 64 KiB is refused and the client closed;
//   - at most max_clients at once (the rest get a one-line refusal and are closed); a descriptor
//     held in reserve lets it refuse clients even out of file descriptors, and accept errors pause
//     accepting for a moment instead of spinning.
//
// Owns the listening descriptor, the clients' descriptors and the socket file (RAII: removed on
// destruction). Construction throws ArmlabError when the socket cannot be made, or when something
// other than a stale socket is at the path (the message names the path and what is there). Not
// realtime: runs on the supervisor's thread.

#include <chrono>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "armlab/core/clock.hpp"
#include "armlab/daemon/request.hpp"

namespace armlab::daemon {

using SteadyTime = std::chrono::steady_clock::time_point;
// Answers one checked request; `received` is when the server read it (for latency figures), `by`
// who sent it.
using RequestCallback =
    std::function<nlohmann::json(const Request& request, SteadyTime received, const Requester& by)>;

struct ControlServerOptions {
  std::size_t max_clients = 32;
  std::size_t requests_per_round = 4;  // per client per poll() call
  std::size_t read_bytes_per_round = 16 * 1024;
  double requests_per_second = 200.0;          // per client, sustained
  double request_burst = 50.0;                 // per client, at once
  std::chrono::milliseconds round_budget{10};  // a round stops serving after this long
  // The socket file's group (members may connect: it is 0660); none: the daemon's own group.
  std::optional<unsigned> group;
};

struct ControlServerCounters {
  std::uint64_t requests = 0;
  std::uint64_t refused_clients = 0;  // over the cap, or out of descriptors
  std::uint64_t accept_errors = 0;
  std::uint64_t handler_errors = 0;  // the handler threw
};

class ControlServer {
 public:
  // Listens on `path`. A socket left by a crashed daemon (nobody answers on it) is replaced; a live
  // one, or anything that is not a socket (a file, a folder, a link), is refused and left alone.
  // The file is 0660 from the moment it exists (never open to others in between), in `group`
  // when given.
  explicit ControlServer(std::filesystem::path path, ControlServerOptions options = {});
  ~ControlServer();
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;

  // Waits up to `timeout` for a connection or a request (or for `extra_fd` to become readable,
  // e.g. a signalfd; -1 for none), serves one fair round of requests with `handle`, and returns
  // whether extra_fd is readable. Returns early while requests are waiting to be served.
  bool poll(Duration timeout, const RequestCallback& handle, int extra_fd = -1);

  const std::filesystem::path& path() const { return path_; }
  std::size_t clients() const { return clients_.size(); }
  const ControlServerCounters& counters() const { return counters_; }
  // The listen backlog: room for a burst of connections well past the client cap.
  int backlog() const;

 private:
  struct Client {
    int fd = -1;
    std::string in;
    std::size_t in_pos = 0;  // start of the first line not yet served
    std::string out;         // replies the client has not taken yet
    double tokens = 0.0;
    SteadyTime refilled{};
    SteadyTime last_read{};
    bool eof = false;
    bool waiting = false;  // complete lines left for a later round
    bool broken = false;
    Requester peer;
  };
  void accept_clients(SteadyTime now);
  void refuse_client(int fd, const std::string& why);
  void read_from(Client& client, SteadyTime now);
  void serve(Client& client, const RequestCallback& handle, SteadyTime round_end);
  void reply(Client& client, const nlohmann::json& reply);
  void flush(Client& client);
  bool may_read(const Client& client) const;

  std::filesystem::path path_;
  ControlServerOptions options_;
  int listen_fd_ = -1;
  int reserve_fd_ = -1;  // closed to accept-and-refuse when out of descriptors
  SteadyTime accept_paused_until_{};
  std::size_t next_first_ = 0;  // round-robin: the client served first next round
  std::vector<Client> clients_;
  ControlServerCounters counters_;
};

}  // namespace armlab::daemon
