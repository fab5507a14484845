#pragma once
// The real cell (cell.hpp): the arm on the U2D2's serial port through the same control stack as
// the simulated cells, and a camera frame source (recorded snapshots today; the RealSense source
// is its own issue). No truth: what the arm does is known only from its servos and the camera.
//
// Set-up throws TransportError (the port: what, where, what to do), ConfigError, and
// arm::ArmStartupError (the servos did not start; torque stays off).

#include <memory>
#include <string>

#include "armlab/cell/cell.hpp"
#include "armlab/cell/control_stack.hpp"

namespace armlab::cell {

struct HardwareCellOptions {
  std::string port = "/dev/ttyDXL";
  ControlStackOptions stack;  // its rate, safety, realtime scheduling, telemetry, logger
  // Reply timeout slack on top of the wire time (0 for real servos; a pty emulator wants a few ms).
  Duration reply_margin = std::chrono::milliseconds(2);
};

// `camera` is the cell's frame source from now on. Throws ArmlabError for a null camera.
std::unique_ptr<Cell> make_hardware_cell(const kinematics::RobotModel& robot,
                                         std::unique_ptr<camera::FrameSource> camera,
                                         const HardwareCellOptions& options);

}  // namespace armlab::cell
