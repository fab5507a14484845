#include "web_bridge.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "armlab/control/controller.hpp"
#include "armlab/control/telemetry_writer.hpp"
#include "armlab/core/paths.hpp"
#include "armlab/core/units.hpp"
#include "armlab/daemon/camera_view.hpp"
#include "armlab/daemon/request.hpp"
#include "armlab/daemon/task_files.hpp"
#include "armlab/kinematics/forward.hpp"
#include "armlab/web/metrics_text.hpp"

namespace armlab::daemon {

using nlohmann::json;

namespace {

constexpr auto kPublishEvery = std::chrono::milliseconds(100);
constexpr auto kCommandWait = std::chrono::seconds(10);
// The camera keeps going this long after a page last asked for a frame (or while one listens on
// /ws): looking costs the driving thread a render and a detection each time.
constexpr auto kWatchedFor = std::chrono::seconds(3);
constexpr std::size_t kTransitionsKept = 12;

std::string error_reply(const std::string& why) {
  return json{{"ok", false}, {"error", why}}.dump();
}

// The chain's points in the world frame, mm: base, each joint's axis point, the wrist, the tool.
json chain_mm(const kinematics::RobotModel& robot, const kinematics::JointArray& q) {
  const kinematics::FkFrames f = kinematics::fk_pox_frames(robot, q);
  json out = json::array();
  const auto add = [&](const Transform& T_base) {
    const Vec3 p = robot.T_world_base * T_base.translation();
    out.push_back({p.x() * 1e3, p.y() * 1e3, p.z() * 1e3});
  };
  add(Transform::Identity());
  for (const Transform& T : f.T_base_joint) add(T);
  add(f.T_base_wrist);
  add(f.T_base_tool);
  return out;
}

}  // namespace

WebBridge::WebBridge(const cell::WebConfig& config, cell::Cell& cell, RequestHandler& handler,
                     TaskService& tasks, std::shared_ptr<spdlog::logger> log)
    : cell_(cell), handler_(handler), tasks_(tasks), log_(std::move(log)) {
  state_.set("{}");
  metrics_.set("");
  if (!config.enabled) return;
  web::WebOptions o;
  o.address = config.address;
  o.port = config.port;
  o.token = config.token;
  o.root = config.root.empty() ? default_web_root() : config.root;
  web::WebHandlers h;
  h.state = [this] { return *state_.get(); };
  h.metrics = [this] { return *metrics_.get(); };
  h.view = [this] {
    const std::shared_ptr<const std::string> view = view_.get();
    return view ? *view : std::string("{}");
  };
  h.camera = [this](bool depth) { return depth ? depth_jpeg_.get() : colour_jpeg_.get(); };
  h.command = [this](const std::string& body, const std::string& peer) {
    return wait_for_reply(std::make_shared<Pending>(Pending{false, body, peer, std::nullopt}));
  };
  h.upload = [this](const std::string& body, const std::string& peer) {
    return wait_for_reply(std::make_shared<Pending>(Pending{true, body, peer, std::nullopt}));
  };
  h.estop = [this](const std::string& peer) {
    // Straight to the controller from this thread: the next tick takes it. The tick count read
    // first lets the state say how many periods it took (tick n or n + 1).
    control::Controller& controller = cell_.controller();
    const std::uint64_t tick = controller.ticks_begun();
    const std::uint64_t ticket = controller.request_estop();
    estop_tick_.store(tick, std::memory_order_relaxed);
    estop_ticket_.store(ticket, std::memory_order_release);
    web_estops_.fetch_add(1);
    log_->warn("estop from the web page ({})", peer);
    return json{{"ok", true}, {"requested", true}, {"ticket", ticket}, {"tick", tick}}.dump();
  };
  h.live = {[this] { return live_.get(); }, [this] { return view_.get(); }};
  server_ = std::make_unique<web::WebServer>(o, std::move(h));
  if (o.root.empty()) {
    log_->warn(
        "web: the page's files were not found (web/ beside armlabd, or web.root in "
        "armlabd.yaml): serving the API only; scripts/setup builds the page");
  }
  log_->info("web: {} (the page{}; /metrics, /api/state, /ws)", server_->url(),
             o.root.empty() ? " is missing" : " from " + o.root.string());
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
std::string WebBridge::wait_for_reply(std::shared_ptr<Pending> pending) {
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

std::string WebBridge::answer(const Pending& p) {
  if (p.upload) return upload(p.body);
  const Result<Request> r = parse_request(p.body);
  if (!r) return error_reply(r.error().message);
  if (moves_the_arm(r->command)) log_->info("{} from the web page ({})", describe_move(*r), p.peer);
  // (No uid: a page's client is known by its address, in the log line above.)
  Requester web;
  web.uid = std::numeric_limits<std::uint32_t>::max();
  web.gid = web.uid;
  return handler_.handle(*r, std::chrono::steady_clock::now(), web).dump();
}

// A task file from the page: kept in <state>/uploads/NAME.yaml (so nothing typed is lost, even
// with errors), then checked as task_run would check it. The page starts it by that path.
std::string WebBridge::upload(const std::string& body) {
  const json j = json::parse(body, nullptr, false);
  if (!j.is_object() || !j.contains("name") || !j["name"].is_string() || !j.contains("yaml") ||
      !j["yaml"].is_string()) {
    return error_reply("a task upload is {\"name\": \"my_task\", \"yaml\": \"<the file's text>\"}");
  }
  const std::string name = j["name"].get<std::string>();
  const bool plain =
      !name.empty() && name.size() <= 64 && std::all_of(name.begin(), name.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
      });
  if (!plain) {
    return error_reply("a task's name is 1 to 64 letters, digits, '_' or '-'; got \"" +
                       name.substr(0, 64) + "\"");
  }
  const std::filesystem::path dir = tasks_.config().state_dir / "uploads";
  const std::filesystem::path file = dir / (name + ".yaml");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  std::ofstream out(file, std::ios::trunc);
  out << j["yaml"].get<std::string>();
  out.close();
  if (ec || !out)
    return error_reply("could not write " + file.string() + ": check the state folder");
  config::Diagnostics diagnostics;
  load_checked_task(tasks_.config().config_dir, file, diagnostics);
  json errors = json::array();
  for (const ConfigDiagnostic& d : diagnostics.items()) {
    errors.push_back(
        {{"line", d.line}, {"column", d.column}, {"message", d.message}, {"text", d.str()}});
  }
  log_->info("task {} uploaded from the web page: {} error(s)", file.string(), errors.size());
  return json{{"ok", errors.empty()}, {"file", file.string()}, {"errors", errors}}.dump();
}

void WebBridge::step() {
  if (!server_) return;
  std::deque<std::shared_ptr<Pending>> work;
  {
    std::lock_guard lock(inbox_mutex_);
    work.swap(inbox_);
  }
  for (auto& p : work) {
    std::string reply = answer(*p);
    std::lock_guard lock(inbox_mutex_);
    p->reply = std::move(reply);
  }
  if (!work.empty()) answered_.notify_all();

  const auto now = std::chrono::steady_clock::now();
  const bool watched = server_->live_clients() > 0 || now - server_->camera_wanted() < kWatchedFor;
  tasks_.set_view_wanted(watched);
  if (watched) {
    tasks_.watch_while_idle();
    publish_view();
  }
  if (now - published_ < kPublishEvery) return;
  published_ = now;
  const json status = handler_.status();
  const json stats = handler_.stats();
  state_.set(status.dump());
  metrics_.set(metrics_text(status, stats));
  live_.set(live_state(status, stats).dump());
}

void WebBridge::publish_view() {
  const std::shared_ptr<const CameraView> view = tasks_.camera_view();
  if (!view || view->frame.sequence == view_sequence_) return;
  view_sequence_ = view->frame.sequence;
  colour_jpeg_.set(camera_jpeg(view->frame, false));
  depth_jpeg_.set(camera_jpeg(view->frame, true));
  // One text for the feed's message and for GET /api/view.
  json o = view->overlay;
  o["type"] = "view";
  view_.set(o.dump());
}

// Everything the page shows but the camera, in one message (docs/web.md, "/ws").
json WebBridge::live_state(const json& status, const json& stats) {
  const control::ControllerState s = handler_.read_state();
  const kinematics::RobotModel& robot = cell_.robot();
  const auto names = robot.joint_names();
  const double following_limit = cell_.controller().config().safety.following_error_rad;
  json joints = json::array();
  for (std::size_t i = 0; i < names.size(); ++i) {
    const kinematics::JointLimits& l = robot.joints[i].limits;
    joints.push_back({{"name", names[i]},
                      {"measured_deg", rad_to_deg(s.measured.position_rad[i])},
                      {"commanded_deg", rad_to_deg(s.commanded.position_rad[i])},
                      {"velocity_deg_s", rad_to_deg(s.measured.velocity_rad_s[i])},
                      {"commanded_velocity_deg_s", rad_to_deg(s.commanded.velocity_rad_s[i])},
                      {"following_error_deg",
                       rad_to_deg(s.commanded.position_rad[i] - s.measured.position_rad[i])},
                      {"effort_nm", s.measured.effort_nm[i]},
                      {"stale", s.measured.stale[i]},
                      {"min_deg", rad_to_deg(l.min_rad)},
                      {"max_deg", rad_to_deg(l.max_rad)},
                      {"velocity_limit_deg_s", rad_to_deg(l.velocity_rad_s)},
                      {"following_limit_deg", rad_to_deg(following_limit)}});
  }
  if (s.last_transition.time != last_transition_at_ && s.ticks > 0) {
    last_transition_at_ = s.last_transition.time;
    transitions_.push_back({{"at_s", to_seconds(s.last_transition.time)},
                            {"from", control::to_string(s.last_transition.from)},
                            {"to", control::to_string(s.last_transition.to)},
                            {"reason", control::reason_key(s.last_transition.cause.reason)},
                            {"why", control::TelemetryWriter::describe(s.last_transition, names)}});
    if (transitions_.size() > kTransitionsKept) transitions_.pop_front();
  }
  // The page's last e-stop: the tick that took it, counted from the tick begun when it came.
  json estop = nullptr;
  if (const std::uint64_t ticket = estop_ticket_.load(std::memory_order_acquire);
      ticket != 0 && s.estops_taken == ticket) {
    const std::uint64_t asked = estop_tick_.load(std::memory_order_relaxed);
    estop = {{"ticket", ticket},
             {"asked_at_tick", asked},
             {"taken_at_tick", s.estop_taken_tick},
             {"periods", static_cast<double>(s.estop_taken_tick) - static_cast<double>(asked)}};
  }
  return {{"type", "state"},
          {"time_s", to_seconds(s.time)},
          {"page_estop", estop},
          {"status", status},
          {"joints", joints},
          {"gripper",
           {{"status", arm::to_string(s.gripper)},
            {"position_rad", s.measured.gripper_position_rad},
            {"effort", s.gripper_effort}}},
          {"chain_mm",
           {{"measured", chain_mm(robot, s.measured.position_rad)},
            {"commanded", chain_mm(robot, s.commanded.position_rad)}}},
          {"transitions", json(transitions_)},
          {"loop", stats["loop"]},
          {"bus", stats["bus"]},
          {"vision", stats["vision"]},
          {"web_estops", web_estops_.load()},
          {"task", tasks_.status()}};
}

// The daemon's counters for Prometheus (docs/fleet.md names each).
std::string WebBridge::metrics_text(const json& st, const json& s) {
  web::MetricsText m;
  const auto num = [](const json& j, const char* key) {
    return j.is_object() && j.contains(key) && j[key].is_number() ? j[key].get<double>() : 0.0;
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
    if (const json& h = loop["wake_late_histogram_us"]; h.is_object()) {
      std::vector<double> bounds, at_most;
      for (const json& b : h["at_most"]) {
        bounds.push_back(b[0].get<double>() * 1e-6);
        at_most.push_back(b[1].get<double>());
      }
      m.histogram("armlabd_loop_wake_late_histogram_seconds",
                  "How late the control thread woke, every period since start", bounds, at_most,
                  num(loop, "cycles"), num(h, "sum") * 1e-6);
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
  if (const json& missed = bus["missed_by_servo"]; missed.is_object()) {
    for (auto it = missed.begin(); it != missed.end(); ++it) {
      m.counter("armlabd_bus_missed_reads_total",
                "Reads that brought no fresh value from a servo (timeout, CRC or error status)",
                it.value().get<double>(), {{"servo", it.key()}});
    }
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
  if (const json& by = s["transitions"]; by.is_object()) {
    for (auto it = by.begin(); it != by.end(); ++it) {
      m.counter("armlabd_safety_transitions_total", "Safety state changes, by their cause",
                it.value().get<double>(), {{"cause", it.key()}});
    }
  }
  m.gauge("armlabd_torque_enabled", "1 while the joints' torque is on",
          st.value("torque", false) ? 1.0 : 0.0);
  const json& vision = s["vision"];
  m.counter("armlabd_vision_looks_total", "Camera looks the world model was built from",
            num(vision, "looks"));
  m.counter("armlabd_vision_detect_seconds_total",
            "Time spent detecting blocks and updating the world model", num(vision, "detect_s"));
  if (vision.is_object() && vision.contains("world_age_s")) {
    m.gauge("armlabd_world_age_seconds", "Age of the world model", num(vision, "world_age_s"));
  }
  if (vision.is_object() && vision.value("calibration_rms_px", json()).is_number()) {
    m.gauge("armlabd_calibration_reprojection_px",
            "RMS reprojection error of the tags in the camera's calibration",
            num(vision, "calibration_rms_px"));
  }
  if (const auto runs = s.find("task_runs"); runs != s.end() && runs->is_object()) {
    for (auto it = runs->begin(); it != runs->end(); ++it) {
      m.counter("armlabd_task_runs_total", "Task runs ended, by how they ended",
                it.value().get<double>(), {{"outcome", it.key()}});
    }
  }
  m.counter("armlabd_socket_requests_total", "Requests from the control socket and the page",
            num(s["socket"], "requests"));
  m.gauge("armlabd_web_clients", "Web clients connected now",
          static_cast<double>(server_->clients()));
  m.gauge("armlabd_web_live_clients", "Web pages following the live feed now",
          static_cast<double>(server_->live_clients()));
  m.counter("armlabd_web_requests_total", "Web requests answered",
            static_cast<double>(server_->requests()));
  m.counter("armlabd_web_refused_total", "Web requests refused (4xx and 5xx)",
            static_cast<double>(server_->refused()));
  return m.text();
}

}  // namespace armlab::daemon
