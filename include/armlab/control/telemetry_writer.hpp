#pragma once
// The normal-priority side of the control loop's rings: telemetry records become a CSV file per run
// and events become log lines. drain() does one pass (lockstep runs call it); start() runs it on a
// thread every few milliseconds. A full ring is counted by the controller, never waited on.

#include <spdlog/logger.h>

#include <array>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "armlab/control/controller.hpp"

namespace armlab::control {

class TelemetryWriter {
 public:
  // csv_path empty: no CSV, events only. Throws ArmlabError if the file cannot be created.
  TelemetryWriter(Controller& controller, const std::filesystem::path& csv_path,
                  std::shared_ptr<spdlog::logger> logger,
                  std::array<std::string, kNumJoints> joint_names);
  ~TelemetryWriter();

  // Called with every record drained, on the writer's thread (run summaries). Set before start().
  void set_observer(std::function<void(const TelemetryRecord&)> observer) {
    observer_ = std::move(observer);
  }

  // Moves everything waiting into the file and the log. Returns the number of records written.
  std::size_t drain();
  void start();
  void stop();

  // "fault: following error: joint not where it was commanded (blocked?) (elbow 12.3 deg, limit 8.6
  // deg)"
  static std::string describe(const Transition& t,
                              const std::array<std::string, kNumJoints>& joint_names);

 private:
  void write_header();
  void log(const ControlEvent& e);

  Controller& controller_;
  std::ofstream csv_;
  std::shared_ptr<spdlog::logger> logger_;
  std::array<std::string, kNumJoints> joint_names_;
  std::function<void(const TelemetryRecord&)> observer_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace armlab::control
