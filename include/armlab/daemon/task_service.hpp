#pragma once
// The daemon's planner thread: runs one task at a time on the daemon's cell, started, followed and
// cancelled from the control socket (`armlabctl task run|status|cancel|list`, `armlabctl world`).
//
// One thread drives a cell (cell/cell.hpp). While a task runs, its thread does: it advances the
// cell, reads the controller's state and sends it commands, and reads the camera. The socket's
// thread then sees the cell only through what this service publishes (the controller's newest
// state, the task's progress, the world model), each copied under a mutex at most once a control
// period, and may still e-stop the arm directly (Controller::request_estop is for any thread).
// Once the task has ended and running() has joined its thread, the socket's thread drives the
// cell again. Every run, finished, failed, cancelled or broken by an exception, appends its
// result record to <state_dir>/results.jsonl (daemon/run_record.hpp).
//
// Not realtime; the planner side of the cell. The socket-side calls are for one thread.

#include <atomic>
#include <filesystem>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "armlab/camera/board.hpp"
#include "armlab/cell/cell.hpp"
#include "armlab/cell/cell_vision.hpp"
#include "armlab/cell/sim_run.hpp"
#include "armlab/core/result.hpp"
#include "armlab/daemon/camera_view.hpp"
#include "armlab/daemon/request.hpp"
#include "armlab/planner/pick_place.hpp"
#include "armlab/planner/task_file.hpp"

namespace armlab::daemon {

struct TaskServiceConfig {
  std::filesystem::path config_dir;  // rx200.yaml, board.yaml and the shipped tasks/
  std::filesystem::path state_dir;   // results.jsonl goes here
  std::string scene;                 // for the record ("" on the real arm)
  std::uint64_t seed = 0;
  std::string mode = "realtime";  // for the record
  double time_limit_s = 600.0;    // a task still running after this much cell time is stopped
  std::size_t recent = 10;        // runs `list` shows
};

class TaskService {
 public:
  TaskService(cell::Cell& cell, const camera::BoardConfig& board, TaskServiceConfig config);
  ~TaskService();  // a running task is cancelled (the arm brakes to rest) and joined
  TaskService(const TaskService&) = delete;
  TaskService& operator=(const TaskService&) = delete;

  // FILE, or NAME in <config>/tasks/, checked first: an error lists every problem with its
  // file:line:column and nothing moves. `ids` is the socket thread's command IDs, lent to the task
  // until it has ended. Refused while a task runs.
  Result<nlohmann::json> start(const std::string& file_or_name, const Requester& by,
                               planner::CommandIds& ids);
  // The running task stops at its next control period: the arm brakes to rest and holds. False
  // when no task runs.
  bool cancel();
  // Whether a task's thread drives the cell. Joins a thread whose task has ended, so once this
  // says false the caller's thread may drive the cell.
  bool running();
  // Blocks until the running task (if any) has ended and been joined.
  void wait();

  // While running(): the controller's newest state as the task's thread last read it.
  control::ControllerState controller_state() const;
  // The task running or last run: name, state, the step, progress, retries, time, its lines.
  nlohmann::json status() const;
  // How many runs ended each way since the daemon started (done, failed, stopped, error).
  nlohmann::json runs_by_outcome() const;
  // The shipped tasks and the recent runs (from results.jsonl).
  nlohmann::json list() const;
  // The world model's blocks, as of the last look, and how old that look is.
  nlohmann::json world() const;
  // Looks, the time spent detecting, and the calibration's reprojection error (null: none).
  nlohmann::json vision_stats() const;
  // The camera's newest frame and what vision made of it, for the page; null before the first.
  // Kept only while someone wants it (set_view_wanted): a copy of each look costs a little.
  std::shared_ptr<const CameraView> camera_view() const;
  void set_view_wanted(bool wanted) { view_wanted_.store(wanted); }
  // Between tasks, on the thread that drives the cell then: a look when one is due (the first
  // calibrates from the tags), so the page's camera keeps moving. Nothing while a task runs: its
  // own looks are the view then.
  void watch_while_idle();
  // Reloads nothing by itself: task files are read when started. The config dir's task names.
  const TaskServiceConfig& config() const { return config_; }
  void set_state_dir(const std::filesystem::path& dir);

 private:
  struct Progress {  // guarded by mutex_
    std::string task;
    std::string file;
    std::string state = "idle";  // idle, running, cancelling, done, failed, stopped, error
    std::string step;            // the last "step N: ..." line
    std::size_t steps_planned = 0;
    std::size_t steps_begun = 0;
    std::size_t retries = 0;  // so far (the final list when ended)
    std::vector<std::string> retry_reasons;
    std::vector<cell::SimRunStep> lines;  // the last kLines said
    double elapsed_s = 0.0;
    std::string started_at;
    Requester by;
    nlohmann::json result;  // the record, once ended
  };
  static constexpr std::size_t kLines = 40;

  // (The task is the thread's own copy, made when it started.)
  void run(const planner::TaskFile& task, planner::CommandIds* ids);
  // One line the task said, `at_s` into the run: into the progress and the log.
  void say(const cell::SimRunStep& line);
  void publish();

  cell::Cell& cell_;
  camera::BoardConfig board_;
  TaskServiceConfig config_;
  cell::CellVision vision_;  // the task thread's while it runs
  std::thread thread_;
  std::atomic<bool> ended_{true};
  std::atomic<bool> cancel_{false};
  bool backing_off_ = false;  // the task thread's: the last line was a retry's back-off

  mutable std::mutex mutex_;
  Progress progress_;
  std::map<std::string, std::uint64_t> outcomes_;  // (under mutex_)
  control::ControllerState state_;
  nlohmann::json world_ = nlohmann::json::array();
  TimePoint world_at_{0};
  std::size_t looks_published_ = 0;
  nlohmann::json vision_stats_ = {{"looks", 0}, {"detect_s", 0.0}, {"calibration_rms_px", nullptr}};
  std::atomic<bool> view_wanted_{false};
  std::uint64_t view_sequence_ = 0;         // the frame the view holds (the driving thread's)
  std::shared_ptr<const CameraView> view_;  // (under mutex_)
};

}  // namespace armlab::daemon
