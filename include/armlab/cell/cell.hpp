#pragma once
// A cell: an arm and the camera over its board, as whatever drives it (the socket's request
// handler, a task, the demo) sees it, whichever body is behind it:
//
//   lockstep sim   the X430 emulator over an in-memory link, MuJoCo, the rendered camera, all
//                  stepped by advance() on a virtual clock (sim_cell.hpp);
//   realtime sim   the control loop on its thread talking over a pty to the emulator, whose
//                  thread steps MuJoCo (sim_cell.hpp);
//   hardware       the control loop on the U2D2's serial port, a camera frame source
//                  (hardware_cell.hpp).
//
// Every body is built from the same ControlStack (control_stack.hpp) and is running once its
// factory returns: the arm started (start-up checks passed, torque on, holding where it lay), the
// control loop ticking. Only the simulated bodies know the truth (SimTruth, sim_cell.hpp).
//
// One thread drives a cell; a realtime body's own threads are internal.

#include <optional>
#include <string>

#include "armlab/camera/frame_source.hpp"
#include "armlab/control/controller.hpp"
#include "armlab/control/loop_statistics.hpp"
#include "armlab/core/clock.hpp"
#include "armlab/kinematics/robot_model.hpp"

namespace armlab::cell {

class SimTruth;

class Cell {
 public:
  virtual ~Cell() = default;

  virtual TimePoint now() const = 0;
  // One control period on: lockstep steps everything; realtime sleeps until the next period.
  // Realtime: once an exception has stopped the control loop (which e-stops and brakes the arm
  // to rest first), rethrows it, here and on every later call; stop() reports it.
  virtual void advance() = 0;
  // Commands in (submit, request_estop), state out: the one way to the arm.
  virtual control::Controller& controller() = 0;
  // The camera as the vision thread reads it: grab(now) gives a new frame every frame period of
  // the cell's clock. Lockstep: call it between advance()s; realtime: from one thread of your own.
  virtual camera::FrameSource& camera() = 0;
  virtual const kinematics::RobotModel& robot() const = 0;

  // Stops the threads and turns the torque off (idempotent), and returns a few lines on how the
  // run went: ticks, loop timing, bus counters, and the body's own (emulator, camera).
  virtual std::string stop() = 0;
  // One line: "lockstep at 200 Hz on a virtual clock", "realtime at 200 Hz, servos on /dev/pts/4".
  virtual std::string describe() const = 0;

  // The control loop's timing so far (rate, cycle and wake-up percentiles, overruns), from any
  // thread; none in lockstep (a virtual clock has no timing) or once stopped.
  virtual std::optional<control::LoopReport> loop_report() const { return std::nullopt; }

  // The simulator's ground truth; null for the hardware body.
  virtual SimTruth* truth() { return nullptr; }
};

}  // namespace armlab::cell
