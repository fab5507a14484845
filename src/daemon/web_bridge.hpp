#pragma once
// The page's side of the daemon: starts the web server (module `web`), publishes the cell's state
// and metrics for it, and carries its moves to the thread that drives the cell. The web threads
// never touch the cell or the request handler: they read what publish() last swapped in, and a
// move waits in the inbox until step() runs it here, as a socket request runs. Only the
// e-stop goes straight to the controller (request_estop is for any thread).

#include <spdlog/logger.h>

#include <atomic>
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
#include "armlab/web/web_server.hpp"

namespace armlab::daemon {

class WebBridge {
 public:
  // Serves `config` (nothing when it is off). Throws ArmlabError when it cannot bind.
  WebBridge(const cell::WebConfig& config, cell::Cell& cell, RequestHandler& handler,
            std::shared_ptr<spdlog::logger> log);
  ~WebBridge();  // the server stops first: no client waits on a bridge that is gone
  WebBridge(const WebBridge&) = delete;
  WebBridge& operator=(const WebBridge&) = delete;

  // On the driving thread, often (each pass of the daemon's loop): publishes a fresh state and
  // metrics at most every 100 ms, and answers the moves that came in.
  void step();
  std::optional<std::string> url() const;

 private:
  struct Pending {
    std::string body;
    std::string peer;
    std::optional<std::string> reply;
  };
  std::string command(const std::string& body, const std::string& peer);
  std::string metrics_text(const nlohmann::json& status);  // (status: what step() published)

  cell::Cell& cell_;
  RequestHandler& handler_;
  std::shared_ptr<spdlog::logger> log_;
  // The newest text, swapped whole: a reader copies the pointer and reads its text outside the
  // lock, which is held only for that copy (libstdc++ 12's atomic<shared_ptr> hides its lock
  // from TSan, so a plain mutex says the same and can be checked).
  class Published {
   public:
    void set(std::string text) {
      auto next = std::make_shared<const std::string>(std::move(text));
      std::lock_guard lock(mutex_);
      text_.swap(next);
    }
    std::shared_ptr<const std::string> get() const {
      std::lock_guard lock(mutex_);
      return text_;
    }

   private:
    mutable std::mutex mutex_;
    std::shared_ptr<const std::string> text_ = std::make_shared<const std::string>();
  };
  Published state_;
  Published metrics_;
  std::chrono::steady_clock::time_point published_{};
  std::mutex inbox_mutex_;
  std::condition_variable answered_;
  std::deque<std::shared_ptr<Pending>> inbox_;
  bool closing_ = false;  // (under inbox_mutex_) no more waits: the bridge is going
  std::atomic<std::uint64_t> web_estops_{0};
  std::unique_ptr<web::WebServer> server_;  // last: destroyed first
};

}  // namespace armlab::daemon
