#include "armlab/control/telemetry_writer.hpp"

#include <chrono>
#include <cstdio>

#include "armlab/core/errors.hpp"
#include "armlab/core/units.hpp"

namespace armlab::control {

TelemetryWriter::TelemetryWriter(Controller& controller, const std::filesystem::path& csv_path,
                                 std::shared_ptr<spdlog::logger> logger,
                                 std::array<std::string, kNumJoints> joint_names)
    : controller_(controller), logger_(std::move(logger)), joint_names_(std::move(joint_names)) {
  if (!csv_path.empty()) {
    if (csv_path.has_parent_path()) std::filesystem::create_directories(csv_path.parent_path());
    csv_.open(csv_path);
    if (!csv_)
      throw ArmlabError("cannot create the telemetry file " + csv_path.string() +
                        " (check the directory)");
    write_header();
  }
}

TelemetryWriter::~TelemetryWriter() {
  stop();
  drain();
}

void TelemetryWriter::write_header() {
  csv_ << "t_s,state,io";
  for (const char* group : {"q_cmd", "qd_cmd", "qdd_cmd", "q_meas", "qd_meas", "effort"}) {
    for (const auto& name : joint_names_) csv_ << ',' << group << '_' << name;
  }
  csv_ << ",gripper_effort,gripper_meas,cycle_us,wake_us\n";
}

std::size_t TelemetryWriter::drain() {
  std::size_t n = 0;
  TelemetryRecord r;
  while (controller_.telemetry().pop(r)) {
    ++n;
    if (observer_) observer_(r);
    if (!csv_.is_open()) continue;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6f,%s,%s", to_seconds(r.time), to_string(r.safety),
                  arm::to_string(r.io));
    csv_ << buf;
    for (const auto* a :
         {&r.commanded_rad, &r.commanded_velocity_rad_s, &r.commanded_acceleration_rad_s2,
          &r.measured_rad, &r.measured_velocity_rad_s, &r.measured_effort_nm}) {
      for (double v : *a) {
        std::snprintf(buf, sizeof buf, ",%.6g", v);
        csv_ << buf;
      }
    }
    std::snprintf(buf, sizeof buf, ",%.6g,%.6g,%.1f,%.1f\n", r.gripper_effort,
                  r.gripper_measured_rad, static_cast<double>(r.cycle.count()) / 1e3,
                  static_cast<double>(r.wake.count()) / 1e3);
    csv_ << buf;
  }
  ControlEvent e;
  while (controller_.events().pop(e)) log(e);
  if (csv_.is_open()) csv_.flush();
  return n;
}

std::string TelemetryWriter::describe(const Transition& t,
                                      const std::array<std::string, kNumJoints>& joint_names) {
  std::string s =
      std::string(to_string(t.from)) + " -> " + to_string(t.to) + ": " + to_string(t.cause.reason);
  const int j = t.cause.joint;
  if (j < 0) return s;
  const std::string name =
      j < static_cast<int>(kNumJoints) ? joint_names[static_cast<std::size_t>(j)] : "gripper";
  char buf[160];
  switch (t.cause.reason) {
    case Reason::kJointLimit:
    case Reason::kCommandLimit:
    case Reason::kFollowingError:
      std::snprintf(buf, sizeof buf, " (%s %.1f deg, limit %.1f deg)", name.c_str(),
                    rad_to_deg(t.cause.value), rad_to_deg(t.cause.limit));
      break;
    case Reason::kVelocityLimit:
      std::snprintf(buf, sizeof buf, " (%s %.1f deg/s, limit %.1f deg/s)", name.c_str(),
                    rad_to_deg(t.cause.value), rad_to_deg(t.cause.limit));
      break;
    case Reason::kBusFailure:
      std::snprintf(buf, sizeof buf, " (%s: %.0f reads in a row failed; check its cable and power)",
                    name.c_str(), t.cause.value);
      break;
    default:
      std::snprintf(buf, sizeof buf, " (%s)", name.c_str());
  }
  return s + buf;
}

void TelemetryWriter::log(const ControlEvent& e) {
  if (!logger_) return;
  switch (e.kind) {
    case ControlEvent::Kind::kTransition: {
      const bool bad = needs_reset(e.transition.to);
      logger_->log(bad ? spdlog::level::err : spdlog::level::info, "control: {}",
                   describe(e.transition, joint_names_));
      break;
    }
    case ControlEvent::Kind::kRefused:
      logger_->warn("control: command {} {}", e.command_id, to_string(e.transition.cause.reason));
      break;
    case ControlEvent::Kind::kTorque:
      logger_->log(e.io == arm::IoResult::kOk ? spdlog::level::info : spdlog::level::err,
                   "control: torque {} ({}): {}", e.transition.cause.value > 0 ? "on" : "off",
                   arm::to_string(e.io), to_string(e.transition.cause.reason));
      break;
    case ControlEvent::Kind::kIoError:
      logger_->warn("control: bus: {}", arm::to_string(e.io));
      break;
  }
}

void TelemetryWriter::start() {
  stop_ = false;
  thread_ = std::thread([this] {
    while (!stop_.load()) {
      drain();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
}

void TelemetryWriter::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

}  // namespace armlab::control
