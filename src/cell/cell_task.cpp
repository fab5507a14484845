#include "armlab/cell/cell_task.hpp"

#include <cstdio>

#include "armlab/control/telemetry_writer.hpp"

namespace armlab::cell {

std::optional<vision::ExtrinsicCalibration> calibrate_camera(
    Cell& cell, CellVision& vision, const CellDriver& driver,
    const std::function<std::string(const vision::ExtrinsicCalibration&)>& note, std::string& why) {
  auto calibration = vision.calibrate(cell, driver.advance);
  if (!calibration) {
    why = calibration.error().message;
    driver.say("camera calibration failed: " + why);
    return std::nullopt;
  }
  char line[160];
  std::snprintf(line, sizeof line, "camera calibrated from %d AprilTags: reprojection RMS %.2f px",
                calibration->tags_used, calibration->reprojection_rms_px);
  driver.say(line + (note ? note(*calibration) : std::string()));
  return std::move(calibration.value());
}

CellTaskResult run_cell_task(Cell& cell, CellVision& vision, planner::CommandIds& ids,
                             const CellTaskRequest& request, const CellDriver& driver) {
  CellTaskResult result;
  const control::ControllerState& state = cell.controller().state();
  if (state.safety != control::SafetyState::kIdle &&
      state.safety != control::SafetyState::kHolding) {
    result.status =
        std::string("the arm is ") + control::to_string(state.safety) + " (" +
        control::TelemetryWriter::describe(state.last_transition, cell.robot().joint_names()) +
        "): a task starts only from idle or holding";
    return result;
  }
  if (request.calibrate) {
    std::string why;
    result.calibration = calibrate_camera(cell, vision, driver, request.calibration_note, why);
    if (!result.calibration) {
      result.status =
          "no task without a calibrated camera: the blocks are found by it (" + why + ")";
      return result;
    }
  } else if (!vision.perception().calibration()) {
    result.status = "no task without a calibrated camera: the blocks are found by it";
    return result;
  }

  if (request.task != nullptr) {
    TaskRunRequest run;
    run.tags_m = request.tags_m;
    result.task_run = run_task(cell, vision, ids, *request.task, run, driver);
    result.ok = result.task_run->ok;
    result.status = result.task_run->status;
  } else {
    StackingRequest stacking;
    stacking.tags_m = request.tags_m;
    stacking.height = request.stack_height;
    result.stacking = run_stacking(cell, vision, ids, stacking, driver);
    result.ok = result.stacking.ok;
    result.status = result.stacking.status;  // (says "interrupted: ..." after a stop)
  }
  return result;
}

}  // namespace armlab::cell
