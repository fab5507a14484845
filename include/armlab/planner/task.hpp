#pragma once
// What the planner thread runs: a task is a step function that looks at the controller's newest
// state and may hand it a command. The thread (or a lockstep runner) calls step() every planner
// period and submits what it returns; the task never touches the arm itself. Not for the control
// tick: a step may plan trajectories and allocate.

#include <optional>
#include <string>

#include "armlab/control/controller.hpp"

namespace armlab::planner {

class Task {
 public:
  virtual ~Task() = default;
  // The command to submit now, if any.
  virtual std::optional<control::ControlCommand> step(TimePoint now,
                                                      const control::ControllerState& state) = 0;
  virtual bool finished() const = 0;
  virtual bool succeeded() const = 0;
  // One line for people: what it is doing now, or what went wrong and where.
  virtual std::string status() const = 0;
};

}  // namespace armlab::planner
