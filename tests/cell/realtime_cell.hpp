#pragma once
// The realtime simulated cell at a pace the build can hold: the normal build's 200 Hz loop and
// 8 ms emulator margin, and under a sanitizer (support/sanitized.hpp) a 100 Hz loop and 30 ms for
// the instrumented emulator thread to answer, so a test fails on what it asserts, not on a servo
// reply the slower build could not send in time.

#include <memory>
#include <utility>

#include "armlab/cell/sim_cell.hpp"
#include "support/sanitized.hpp"

namespace armlab::cell {

inline std::unique_ptr<SimCell> paced_realtime_cell(SimCellConfig config,
                                                    SimCellOptions options = {}) {
  options.stack.rate_hz = testing::unless_sanitized(options.stack.rate_hz, 100.0);
  options.emulator_margin_ms = testing::unless_sanitized(options.emulator_margin_ms, 30);
  return make_realtime_cell(std::move(config), options);
}

}  // namespace armlab::cell
