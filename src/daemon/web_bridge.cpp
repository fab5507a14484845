#include "web_bridge.hpp"

#include <chrono>
#include <limits>
#include <nlohmann/json.hpp>

#include "armlab/control/controller.hpp"
#include "armlab/daemon/request.hpp"
#include "armlab/web/metrics_text.hpp"

namespace armlab::daemon {

using nlohmann::json;

namespace {

constexpr auto kPublishEvery = std::chrono::milliseconds(100);
constexpr auto kCommandWait = std::chrono::seconds(10);

std::string error_reply(const std::string& why) {
  return json{{"ok", false}, {"error", why}}.dump();
}

}  // namespace

WebBridge::WebBridge(const cell::WebConfig& config, cell::Cell& cell, RequestHandler& handler,
                     std::shared_ptr<spdlog::logger> log)
    : cell_(cell), handler_(handler), log_(std::move(log)) {
  state_.set("{}");
  if (!config.enabled) return;
  web::WebOptions o;
  o.address = config.address;
  o.port = config.port;
  o.token = config.token;
  web::WebHandlers h;
  h.state = [this] { return *state_.get(); };
  h.metrics = [this] { return *metrics_.get(); };
  h.command = [this](const std::string& body, const std::string& peer) {
    return command(body, peer);
  };
  h.estop = [this](const std::string& peer) {
    // Straight to the controller from this thread: the next tick takes it.
    const std::uint64_t ticket = cell_.controller().request_estop();
    web_estops_.fetch_add(1);
    log_->warn("estop from the web page ({})", peer);
    return json{{"ok", true}, {"requested", true}, {"ticket", ticket}}.dump();
  };
  server_ = std::make_unique<web::WebServer>(o, std::move(h));
  log_->info("web: {} (/metrics, /api/state, /api/command, /api/estop)", server_->url());
}

WebBridge::~WebBridge() {
  {
    // Waiting clients are told, then the server joins their threads.
    std::lock_guard lock(inbox_mutex_);
    closing_ = true;
    for (auto& p : inbox_) p->reply = error_reply("the daemon is stopping");
    inbox_.clear();
  }
  answered_.notify_all();
  server_.reset();
}

std::optional<std::string> WebBridge::url() const {
  return server_ ? std::optional(server_->url()) : std::nullopt;
}

// On a client's thread: queued for the driving thread, waited for.
std::string WebBridge::command(const std::string& body, const std::string& peer) {
  auto pending = std::make_shared<Pending>();
  pending->body = body;
  pending->peer = peer;
  std::unique_lock lock(inbox_mutex_);
  if (closing_) return error_reply("the daemon is stopping");
  if (inbox_.size() >= 64) return error_reply("busy: 64 requests from the page are waiting");
  inbox_.push_back(pending);
  if (!answered_.wait_for(lock, kCommandWait, [&] { return pending->reply.has_value(); })) {
    std::erase(inbox_, pending);
    return error_reply("the daemon did not answer within 10 s");
  }
  return *pending->reply;
}

void WebBridge::step() {
  if (!server_) return;
  std::deque<std::shared_ptr<Pending>> work;
  {
    std::lock_guard lock(inbox_mutex_);
    work.swap(inbox_);
  }
  for (auto& p : work) {
    const Result<Request> r = parse_request(p->body);
    std::string reply;
    if (!r) {
      reply = error_reply(r.error().message);
    } else {
      if (moves_the_arm(r->command)) {
        log_->info("{}{} from the web page ({})", to_string(r->command),
                   r->command == Request::Command::kTaskRun ? " " + r->task : std::string(),
                   p->peer);
      }
      // (No uid: a page's client is known by its address, in the log line above.)
      Requester web;
      web.uid = std::numeric_limits<std::uint32_t>::max();
      web.gid = web.uid;
      reply = handler_.handle(*r, std::chrono::steady_clock::now(), web).dump();
    }
    std::lock_guard lock(inbox_mutex_);
    p->reply = std::move(reply);
  }
  if (!work.empty()) answered_.notify_all();

  const auto now = std::chrono::steady_clock::now();
  if (now - published_ < kPublishEvery) return;
  published_ = now;
  const json status = handler_.status();
  state_.set(status.dump());
  metrics_.set(metrics_text(status));
}

// The daemon's counters for Prometheus (docs/fleet.md names each).
std::string WebBridge::metrics_text(const json& st) {
  const json s = handler_.stats();
  web::MetricsText m;
  const auto num = [](const json& j, const char* key) {
    return j.contains(key) && j[key].is_number() ? j[key].get<double>() : 0.0;
  };
  m.counter("armlabd_control_ticks_total", "Control periods the controller has run",
            num(s, "ticks"));
  if (const json& loop = s["loop"]; loop.is_object()) {
    m.gauge("armlabd_loop_target_rate_hz", "The control loop's configured rate",
            num(loop, "target_rate_hz"));
    m.gauge("armlabd_loop_rate_hz", "The control loop's achieved rate",
            num(loop, "achieved_rate_hz"));
    m.counter("armlabd_loop_overruns_total", "Control periods that ran past their deadline",
              num(loop, "overruns"));
    for (const auto& [family, key, help] :
         {std::tuple{"armlabd_loop_cycle_seconds", "cycle_us", "One control period's work"},
          std::tuple{"armlabd_loop_wake_late_seconds", "wake_late_us",
                     "How late the control thread woke for its period"}}) {
      for (const char* q : {"p50", "p99", "max"}) {
        const char* quantile = q[1] == '5' ? "0.5" : q[1] == '9' ? "0.99" : "1";
        m.gauge(family, help, num(loop[key], q) * 1e-6, {{"quantile", quantile}});
      }
    }
  }
  const json& bus = s["bus"];
  for (const auto& [key, name, help] :
       {std::tuple{"reads", "armlabd_bus_reads_total", "Servo bus reads"},
        std::tuple{"writes", "armlabd_bus_writes_total", "Servo bus writes"},
        std::tuple{"partial_reads", "armlabd_bus_partial_reads_total",
                   "Sync reads some servo did not answer"},
        std::tuple{"timeouts", "armlabd_bus_timeouts_total", "Servo replies that never came"},
        std::tuple{"disconnected", "armlabd_bus_disconnected_total", "Reads on a lost port"},
        std::tuple{"write_errors", "armlabd_bus_write_errors_total", "Failed bus writes"}}) {
    m.counter(name, help, num(bus, key));
  }
  m.counter("armlabd_telemetry_dropped_total", "Telemetry records the writer had no room for",
            num(s, "telemetry_dropped"));
  m.counter("armlabd_events_dropped_total", "Control events the log had no room for",
            num(s, "events_dropped"));
  m.counter("armlabd_estops_total", "E-stops the controller has taken", num(st, "estops_taken"));
  m.counter("armlabd_web_estops_total", "E-stops sent from the web page",
            static_cast<double>(web_estops_.load()));
  m.gauge("armlabd_safety_state", "The controller's safety state (1 for the current one)", 1.0,
          {{"state", st.value("safety", "unknown")}});
  m.gauge("armlabd_torque_enabled", "1 while the joints' torque is on",
          st.value("torque", false) ? 1.0 : 0.0);
  m.counter("armlabd_vision_looks_total", "Camera looks the world model was built from",
            num(s["vision"], "looks"));
  if (s["vision"].contains("world_age_s")) {
    m.gauge("armlabd_world_age_seconds", "Age of the world model", num(s["vision"], "world_age_s"));
  }
  if (const auto runs = s.find("task_runs"); runs != s.end() && runs->is_object()) {
    for (auto it = runs->begin(); it != runs->end(); ++it) {
      m.counter("armlabd_task_runs_total", "Task runs ended, by how they ended",
                it.value().get<double>(), {{"outcome", it.key()}});
    }
  }
  m.counter("armlabd_socket_requests_total", "Requests from the control socket and the page",
            num(s["socket"], "requests"));
  if (server_) {
    m.gauge("armlabd_web_clients", "Web clients connected now",
            static_cast<double>(server_->clients()));
    m.counter("armlabd_web_requests_total", "Web requests answered",
              static_cast<double>(server_->requests()));
    m.counter("armlabd_web_refused_total", "Web requests refused (4xx and 5xx)",
              static_cast<double>(server_->refused()));
  }
  return m.text();
}

}  // namespace armlab::daemon
