#pragma once
// The page's side of the daemon: starts the web server (module `web`), publishes the cell's state,
// metrics and camera for it, and carries its moves to the thread that drives the cell. The web
// threads never touch the cell, the request handler or the task service: they read what step()
// last swapped in, and a move or an uploaded task waits in the inbox until step() runs it here,
// as a socket request runs. Only the e-stop goes straight to the controller (request_estop is for
// any thread).

#include <spdlog/logger.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "armlab/cell/cell.hpp"
#include "armlab/cell/cell_config.hpp"
#include "armlab/daemon/request_handler.hpp"
#include "armlab/daemon/task_service.hpp"
#include "armlab/web/published.hpp"
#include "armlab/web/web_server.hpp"

namespace armlab::daemon {

class WebBridge {
 public:
  // Serves `config` (nothing when it is off). Throws ArmlabError when it cannot bind.
  WebBridge(const cell::WebConfig& config, cell::Cell& cell, RequestHandler& handler,
            TaskService& tasks, std::shared_ptr<spdlog::logger> log);
  ~WebBridge();  // the server stops first: no client waits on a bridge that is gone
  WebBridge(const WebBridge&) = delete;
  WebBridge& operator=(const WebBridge&) = delete;

  // On the driving thread, often (each pass of the daemon's loop): answers the moves that came in,
  // keeps the camera going while a page watches, and publishes a fresh state and metrics at most
  // every 100 ms.
  void step();
  std::optional<std::string> url() const;

 private:
  struct Pending {
    bool upload = false;  // a task file for POST /api/task, else a request for /api/command
    std::string body;
    std::string peer;
    std::optional<std::string> reply;
  };
  std::string wait_for_reply(std::shared_ptr<Pending> pending);
  std::string answer(const Pending& p);
  std::string upload(const std::string& body);
  void publish_view();
  nlohmann::json live_state(const nlohmann::json& status, const nlohmann::json& stats);
  std::string metrics_text(const nlohmann::json& status, const nlohmann::json& stats);

  cell::Cell& cell_;
  RequestHandler& handler_;
  TaskService& tasks_;
  std::shared_ptr<spdlog::logger> log_;
  web::Published state_;    // GET /api/state
  web::Published metrics_;  // GET /metrics
  web::Published live_;     // /ws: {"type": "state", ...}
  web::Published view_;     // /ws and GET /api/view: {"type": "view", ...} (null before one)
  web::Published colour_jpeg_;
  web::Published depth_jpeg_;
  std::chrono::steady_clock::time_point published_{};
  std::uint64_t view_sequence_ = 0;  // the frame last encoded
  // The safety transitions seen, newest last (the controller keeps only its last one).
  std::deque<nlohmann::json> transitions_;
  TimePoint last_transition_at_{-1};
  std::mutex inbox_mutex_;
  std::condition_variable answered_;
  std::deque<std::shared_ptr<Pending>> inbox_;
  bool closing_ = false;  // (under inbox_mutex_) no more waits: the bridge is going
  std::atomic<std::uint64_t> web_estops_{0};
  std::atomic<std::uint64_t> estop_ticket_{0};  // the page's last e-stop, and the tick begun then
  std::atomic<std::uint64_t> estop_tick_{0};
  std::unique_ptr<web::WebServer> server_;  // last: destroyed first
};

}  // namespace armlab::daemon
