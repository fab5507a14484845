#include "armlab/cell/snapshots.hpp"

#include <chrono>
#include <cstdio>
#include <thread>

#include "armlab/cell/sim_truth.hpp"

namespace armlab::cell {

Result<camera::Snapshot> take_snapshot(Cell& cell, double timeout_s) {
  if (SimTruth* truth = cell.truth()) return truth->snapshot();
  camera::Snapshot snapshot;
  snapshot.truth.scene = "hardware: " + cell.describe();
  const TimePoint until = cell.now() + from_seconds(timeout_s);
  for (;;) {
    switch (cell.camera().grab(cell.now(), snapshot.frame)) {
      case camera::GrabResult::kFrame:
        return snapshot;
      case camera::GrabResult::kEnd:
        return Error{
            "snapshot: the camera has no more frames (a replay that does not loop: "
            "camera.loop in armlabd.yaml)"};
      case camera::GrabResult::kError:
        return Error{"snapshot: the camera failed: " + cell.camera().last_error()};
      case camera::GrabResult::kNotReady:
        break;
    }
    if (cell.now() >= until) {
      char line[120];
      std::snprintf(line, sizeof line, "snapshot: no frame from the camera within %.1f s",
                    timeout_s);
      return Error{line};
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

Status write_snapshot(Cell& cell, const std::filesystem::path& dir) {
  Result<camera::Snapshot> snapshot = take_snapshot(cell);
  if (!snapshot) return snapshot.error();
  return camera::write_snapshot(dir, *snapshot);
}

Result<std::filesystem::path> write_numbered_snapshot(Cell& cell, const std::filesystem::path& dir,
                                                      std::size_t index) {
  char name[32];
  std::snprintf(name, sizeof name, "snapshot_%03zu", index);
  const std::filesystem::path to = dir / name;
  if (const Status st = write_snapshot(cell, to); !st) return st.error();
  return to;
}

}  // namespace armlab::cell
