// libFuzzer: task files. The bytes are a task file's text, read against the shipped arm
// (config/rx200.yaml), the lab's four tags and the shipped board regions. It must never crash,
// hang or balloon; every diagnostic names the file and says something; a task that reads without
// diagnostics unrolls within the step limit, describes every step, and every target it solved is
// within the joint limits.
// Any crash, sanitizer report, timeout, out-of-memory or broken invariant is a finding.

#include <cstdint>
#include <cstdlib>
#include <string>

#include "armlab/kinematics/robot_model.hpp"
#include "armlab/planner/task_file.hpp"

namespace {

using namespace armlab;

void require(bool condition) {
  if (!condition) std::abort();
}

struct Fixture {
  kinematics::RobotModel robot =
      kinematics::load_robot_model(ARMLAB_SOURCE_DIR "/config/rx200.yaml");
  planner::TaskContext context;
  Fixture() {
    context.tags = {{1, Vec3(-0.25, -0.025, 0)},
                    {2, Vec3(0.25, -0.025, 0)},
                    {3, Vec3(0.25, 0.275, 0)},
                    {4, Vec3(-0.25, 0.275, 0)}};
    config::Diagnostics diag;
    context.board_regions =
        planner::load_board_regions(ARMLAB_SOURCE_DIR "/config/board.yaml", context.tags, diag);
    require(diag.empty());
    context.robot = &robot;
    context.task_dir = ARMLAB_SOURCE_DIR "/config/tasks";
  }
};

void check_target(const Fixture& f, const planner::FixedTarget& t) {
  if (t.solved) require(f.robot.within_limits(t.q_rad));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const Fixture fixture;
  const std::string text(reinterpret_cast<const char*>(data), size);
  config::Diagnostics diag;
  const planner::TaskFile task = planner::parse_task(text, "fuzz.yaml", fixture.context, diag);
  for (const auto& d : diag.items()) {
    require(d.file == "fuzz.yaml");
    require(!d.message.empty());
    require(!d.str().empty());
  }
  if (!diag.empty()) return 0;
  const auto plan = planner::expand(task);
  require(!plan.empty() && plan.size() <= planner::kMaxPlannedSteps);
  for (const auto& step : plan) {
    require(!planner::describe(step).empty());
    const auto& a = step.step->action;
    if (const auto* p = std::get_if<planner::PlaceStep>(&a)) {
      if (const auto* at = std::get_if<planner::PlaceAtPoint>(&p->target))
        check_target(fixture, at->target);
    }
    if (const auto* m = std::get_if<planner::MoveStep>(&a)) {
      if (m->kind == planner::MoveStep::Kind::kToolPose) check_target(fixture, m->tool);
    }
    if (const auto* l = std::get_if<planner::LineUpStep>(&a)) {
      for (const auto& s : l->slots) check_target(fixture, s);
    }
  }
  return 0;
}
