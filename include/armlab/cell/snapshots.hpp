#pragma once
// What a cell's camera sees now, as a snapshot folder (camera/snapshot.hpp): with the truth in a
// simulated cell; in the hardware cell the camera's next frame, with an empty truth. SIGUSR1 and
// `armlabctl snapshot` ask for them while the cell runs.
//
// File I/O; never on the control thread.

#include <cstddef>
#include <filesystem>

#include "armlab/camera/snapshot.hpp"
#include "armlab/cell/cell.hpp"
#include "armlab/core/result.hpp"

namespace armlab::cell {

// Simulated: renders now. Hardware: waits up to `timeout_s` (of the cell's clock, advancing it
// only through the camera's own schedule: the caller's thread sleeps) for the camera's next frame.
// Not for a cell whose camera another thread is reading (the camera source has one reader).
Result<camera::Snapshot> take_snapshot(Cell& cell, double timeout_s = 1.0);

// take_snapshot into `dir`.
Status write_snapshot(Cell& cell, const std::filesystem::path& dir);

// Into dir/snapshot_NNN (NNN = `index`): the snapshots SIGUSR1 asks of `sim run` and of
// `armlabd run`. The folder written, or why not.
Result<std::filesystem::path> write_numbered_snapshot(Cell& cell, const std::filesystem::path& dir,
                                                      std::size_t index);

}  // namespace armlab::cell
