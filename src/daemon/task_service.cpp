#include "armlab/daemon/task_service.hpp"

#include <spdlog/spdlog.h>

#include <deque>
#include <fstream>

#include "armlab/cell/cell_task.hpp"
#include "armlab/cell/motion.hpp"
#include "armlab/cell/sim_run.hpp"
#include "armlab/cell/sim_truth.hpp"
#include "armlab/control/telemetry_writer.hpp"
#include "armlab/daemon/run_record.hpp"
#include "armlab/daemon/task_files.hpp"
#include "armlab/world/scoring.hpp"

namespace armlab::daemon {
namespace {

using nlohmann::json;

constexpr const char* kBackOff = ": to try again, ";

}  // namespace

TaskService::TaskService(cell::Cell& cell, const camera::BoardConfig& board,
                         TaskServiceConfig config)
    : cell_(cell), board_(board), config_(std::move(config)), vision_(cell.robot(), board) {}

TaskService::~TaskService() {
  cancel();
  wait();
}

bool TaskService::running() {
  if (thread_.joinable() && ended_.load(std::memory_order_acquire)) thread_.join();
  return thread_.joinable();
}

void TaskService::wait() {
  if (thread_.joinable()) thread_.join();
}

bool TaskService::cancel() {
  if (!running()) return false;
  cancel_.store(true, std::memory_order_release);
  std::lock_guard lock(mutex_);
  if (progress_.state == "running") progress_.state = "cancelling";
  return true;
}

void TaskService::set_state_dir(const std::filesystem::path& dir) {
  std::lock_guard lock(mutex_);
  config_.state_dir = dir;
}

Result<json> TaskService::start(const std::string& file_or_name, const Requester& by,
                                planner::CommandIds& ids) {
  if (running()) {
    std::lock_guard lock(mutex_);
    return Error{"task_run: " + progress_.task + " is running (" + progress_.step +
                 "): armlabctl task status follows it, armlabctl task cancel stops it"};
  }
  const std::filesystem::path path = resolve_task(config_.config_dir, file_or_name);
  config::Diagnostics diagnostics;
  bool config_broken = false;
  std::optional<planner::TaskFile> task =
      load_checked_task(config_.config_dir, path, diagnostics, &config_broken);
  if (!task) {
    std::string message;
    for (const auto& d : diagnostics.items()) message += d.str() + "\n";
    message += config_broken
                   ? path.string() + ": not checked: the config in " + config_.config_dir.string() +
                         " has errors (armlabd check-config names them)"
                   : path.string() + ": " + std::to_string(diagnostics.size()) +
                         " error(s): the task did not start and nothing moved; fix "
                         "them (armlabd check-task " +
                         path.string() + ") and run it again";
    return Error{message};
  }
  const control::ControllerState& s = cell_.controller().state();
  if (s.safety != control::SafetyState::kIdle && s.safety != control::SafetyState::kHolding) {
    return Error{
        std::string("task_run: the arm is ") + control::to_string(s.safety) + " (" +
        control::TelemetryWriter::describe(s.last_transition, cell_.robot().joint_names()) +
        "): a task starts only from idle or holding (armlabctl reset, enable, or wait "
        "for the move to end)"};
  }
  const std::size_t planned = planner::expand(*task).size();
  {
    std::lock_guard lock(mutex_);
    progress_ = Progress{};
    progress_.task = task->name.empty() ? path.stem().string() : task->name;
    progress_.file = path.string();
    progress_.state = "running";
    progress_.steps_planned = planned;
    progress_.started_at = utc_now_iso8601();
    progress_.by = by;
    state_ = s;
  }
  spdlog::info("task {} ({}) started by uid {} (pid {}): {} steps", task->name, path.string(),
               by.uid, by.pid, planned);
  cancel_.store(false);
  ended_.store(false);
  backing_off_ = false;
  json reply = {
      {"ok", true}, {"task", task->name}, {"file", path.string()}, {"steps_planned", planned}};
  thread_ = std::thread(&TaskService::run, this, std::move(*task), &ids);
  return reply;
}

void TaskService::say(const cell::SimRunStep& line) {
  const bool backing_off = line.what.find(kBackOff) != std::string::npos;
  std::lock_guard lock(mutex_);
  Progress& p = progress_;
  p.elapsed_s = line.at_s;
  p.lines.push_back(line);
  if (p.lines.size() > kLines) p.lines.erase(p.lines.begin());
  if (line.what.rfind("step ", 0) == 0) {
    p.step = line.what;
    ++p.steps_begun;
  }
  if (backing_off && !backing_off_) ++p.retries;
  backing_off_ = backing_off;
  spdlog::info("task {}: {}", p.task, line.what);
}

void TaskService::publish() {
  const control::ControllerState& s = cell_.controller().state();
  // (Made outside the lock: the socket's thread reads the state under it.)
  std::shared_ptr<const CameraView> view;
  if (view_wanted_.load() && vision_.frame().sequence != view_sequence_) {
    view_sequence_ = vision_.frame().sequence;
    view = make_camera_view(vision_, board_, to_seconds(cell_.now()));
  }
  std::lock_guard lock(mutex_);
  state_ = s;
  if (view) view_ = std::move(view);
  if (vision_.looks() != looks_published_) {
    looks_published_ = vision_.looks();
    world_ = world_json(vision_.world().blocks(), vision_.colour_names());
    world_at_ = cell_.now();
    const auto& calibration = vision_.perception().calibration();
    vision_stats_ = {
        {"looks", vision_.looks()},
        {"detect_s", vision_.detect_seconds()},
        {"calibration_rms_px",
         calibration ? nlohmann::json(calibration->reprojection_rms_px) : nlohmann::json(nullptr)}};
  }
}

json TaskService::vision_stats() const {
  std::lock_guard lock(mutex_);
  return vision_stats_;
}

std::shared_ptr<const CameraView> TaskService::camera_view() const {
  std::lock_guard lock(mutex_);
  return view_;
}

void TaskService::watch_while_idle() {
  if (running() || !view_wanted_.load()) return;
  if (vision_.watch(cell_)) publish();
}

void TaskService::run(const planner::TaskFile& task, planner::CommandIds* ids) {
  const TimePoint t0 = cell_.now();
  const auto t0_wall = std::chrono::steady_clock::now();
  RunRecordInfo info;
  info.task = task.name;
  info.scene = config_.scene;
  info.seed = config_.seed;
  info.mode = config_.mode;
  {
    std::lock_guard lock(mutex_);
    info.started_at = progress_.started_at;
  }
  // Every line for the record (the status keeps only the last few).
  std::vector<cell::SimRunStep> said;
  const auto speak = [&](const std::string& line) {
    said.push_back({to_seconds(cell_.now() - t0), line});
    say(said.back());
  };
  const auto advance = [&] {
    cell_.advance();
    publish();
  };
  bool braked = false;
  const auto keep_going = [&] {
    if (!braked && cancel_.load(std::memory_order_acquire)) {
      braked = true;
      const bool sent = cell::brake_to_rest(cell_, ids->take());
      publish();
      speak(sent ? "cancelled: the arm brakes to rest and holds"
                 : "cancelled, but the controller took no stop command (queue full)");
    }
    return !braked;
  };
  const sim::ScoringRules rules = sim::scoring_rules_for(board_);
  cell::CellDriver driver{advance, keep_going, speak, t0 + from_seconds(config_.time_limit_s)};
  cell::CellTaskRequest request;
  request.task = &task;
  request.tags_m = rules.tag_positions_m;
  request.stack_height = rules.stack_height;

  json record;
  try {
    cell::CellTaskResult done = cell::run_cell_task(cell_, vision_, *ids, request, driver);
    cell::SimRunResult r;
    r.calibration = std::move(done.calibration);
    r.task_run = std::move(done.task_run);
    r.stacking = std::move(done.stacking);
    r.task_ok = done.ok;
    r.task_status = done.status;
    r.looks = vision_.looks();
    r.world = vision_.world().blocks();
    r.colour_names = vision_.colour_names();
    // The simulator scores the task's event from its truth (after a second to settle, unless
    // cancelled); the real arm has no truth to score by.
    cell::SimTruth* truth = cell_.truth();
    const auto event = sim::event_from_name(task.event);
    if (truth != nullptr && event) {
      const TimePoint settled = cell_.now() + from_seconds(1.0);
      while (cell_.now() < settled && keep_going()) advance();
      r.score = sim::score_event(*event, truth->blocks(), rules);
    }
    r.steps = said;
    r.sim_time_s = to_seconds(cell_.now() - t0);
    r.wall_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_wall).count();
    record = run_record(info, r);
    if (truth == nullptr || !event) record["score"] = nullptr;
    if (braked && !r.task_ok) record["outcome"] = "stopped";  // cancelled
  } catch (const std::exception& e) {
    // The arm must not be left moving: brake, then say what broke.
    cell::brake_after_error(cell_);
    record = failed_run_record(info, e.what());
    speak(std::string("the task broke off: ") + e.what() + "; the arm braked to rest");
  }
  std::filesystem::path state_dir;
  {
    std::lock_guard lock(mutex_);
    record["by_uid"] = progress_.by.uid;
    record["file"] = progress_.file;
    state_dir = config_.state_dir;
  }
  if (const Status st = append_record(state_dir / "results.jsonl", record); !st)
    speak("the result record is lost: " + st.error().message);
  publish();
  {
    std::lock_guard lock(mutex_);
    progress_.state = record.value("outcome", "error");
    ++outcomes_[progress_.state];
    if (record.contains("retries") && record["retries"].is_array()) {
      progress_.retry_reasons = record["retries"].get<std::vector<std::string>>();
      progress_.retries = progress_.retry_reasons.size();
    }
    record.erase("world");  // `armlabctl world` shows it; the status stays short
    record.erase("steps");
    progress_.result = std::move(record);
    spdlog::info("task {} ended: {} ({})", progress_.task, progress_.state,
                 progress_.result.value("status", ""));
  }
  ended_.store(true, std::memory_order_release);
}

control::ControllerState TaskService::controller_state() const {
  std::lock_guard lock(mutex_);
  return state_;
}

json TaskService::status() const {
  std::lock_guard lock(mutex_);
  const Progress& p = progress_;
  json lines = json::array();
  for (const cell::SimRunStep& l : p.lines) lines.push_back({{"at_s", l.at_s}, {"what", l.what}});
  json out = {{"ok", true},
              {"task", p.task},
              {"file", p.file},
              {"state", p.state},
              {"running", !ended_.load(std::memory_order_acquire)},
              {"step", p.step},
              {"steps_begun", p.steps_begun},
              {"steps_planned", p.steps_planned},
              {"retries", p.retries},
              {"retry_reasons", p.retry_reasons},
              {"elapsed_s", p.elapsed_s},
              {"started_at", p.started_at},
              {"by_uid", p.by.uid},
              {"lines", lines}};
  if (!p.result.is_null()) out["result"] = p.result;
  return out;
}

json TaskService::runs_by_outcome() const {
  std::lock_guard lock(mutex_);
  json out = json::object();
  for (const auto& [outcome, n] : outcomes_) out[outcome] = n;
  return out;
}

json TaskService::list() const {
  json shipped = json::array();
  for (const std::string& name : shipped_tasks(config_.config_dir)) shipped.push_back(name);
  std::filesystem::path file;
  {
    std::lock_guard lock(mutex_);
    file = config_.state_dir / "results.jsonl";
  }
  std::deque<json> recent;
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);) {
    json r = json::parse(line, nullptr, false);
    if (r.is_discarded() || !r.is_object()) continue;  // a torn line (a crash mid-write)
    json score = r.value("score", json());
    recent.push_back(
        {{"task", r.value("task", "")},
         {"started_at", r.value("started_at", "")},
         {"outcome", r.value("outcome", "")},
         {"status", r.value("status", "")},
         {"points", score.is_object() ? score.value("points", json()) : json()},
         {"max_points", score.is_object() ? score.value("max_points", json()) : json()},
         {"sim_time_s", r.value("sim_time_s", json())}});
    if (recent.size() > config_.recent) recent.pop_front();
  }
  return {{"ok", true},
          {"shipped", shipped},
          {"tasks_dir", (config_.config_dir / "tasks").string()},
          {"recent", json(std::vector<json>(recent.begin(), recent.end()))},
          {"results", file.string()}};
}

json TaskService::world() const {
  std::lock_guard lock(mutex_);
  if (looks_published_ == 0) {
    return {{"ok", true},
            {"blocks", json::array()},
            {"looks", 0},
            {"note", "no look yet: the world model fills while a task runs (armlabctl task run)"}};
  }
  return {{"ok", true},
          {"blocks", world_},
          {"looks", looks_published_},
          {"age_s", to_seconds(cell_.now() - world_at_)}};
}

}  // namespace armlab::daemon
