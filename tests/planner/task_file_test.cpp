// The task language: every step reads into its value, every mistake is reported at its
// file:line:column with what is allowed, hostile files are refused quickly, and the shipped tasks
// check out against the shipped board and arm.

#include "armlab/planner/task_file.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "armlab/camera/board.hpp"
#include "armlab/kinematics/robot_model.hpp"
#include "support/property.hpp"

namespace {

using namespace armlab;
using namespace armlab::planner;
using armlab::testing::source_path;
using namespace std::string_literals;

struct Shipped {
  kinematics::RobotModel robot = kinematics::load_robot_model(source_path("config/rx200.yaml"));
  TaskContext context;
  Shipped() {
    const auto board = camera::load_board_config(source_path("config/board.yaml"));
    for (const auto& t : board.tags) context.tags.push_back({t.id, t.T_world_tag.translation()});
    config::Diagnostics diag;
    context.board_regions =
        load_board_regions(source_path("config/board.yaml"), context.tags, diag);
    EXPECT_TRUE(diag.empty()) << (diag.empty() ? "" : diag.items()[0].str());
    context.robot = &robot;
    context.task_dir = source_path("config/tasks");
  }
};

const Shipped& shipped() {
  static const Shipped s;
  return s;
}

struct Parsed {
  TaskFile task;
  config::Diagnostics diag;
  std::string all() const {
    std::string s;
    for (const auto& d : diag.items()) s += d.str() + "\n";
    return s;
  }
};

Parsed parse(const std::string& text) {
  Parsed p;
  p.task = parse_task(text, "t.yaml", shipped().context, p.diag);
  return p;
}

// A task with `steps` as its step list, from line 3 on.
std::string task_with(const std::string& steps) {
  return "name: t\nsteps:\n" + steps;
}

// Exactly one diagnostic, and it reads `expected`.
void expect_one(const std::string& text, const std::string& expected) {
  const Parsed p = parse(text);
  ASSERT_EQ(p.diag.size(), 1u) << p.all();
  EXPECT_EQ(p.diag.items()[0].str(), expected);
}

void expect_contains(const std::string& text, const std::string& location,
                     const std::string& words) {
  const Parsed p = parse(text);
  ASSERT_EQ(p.diag.size(), 1u) << p.all();
  const std::string s = p.diag.items()[0].str();
  EXPECT_EQ(s.rfind(location, 0), 0u) << s;
  EXPECT_NE(s.find(words), std::string::npos) << s;
}

template <class T>
const T& action(const TaskFile& task, std::size_t i) {
  return std::get<T>(task.steps.at(i).action);
}

TEST(TaskFile, EveryStepReadsIntoItsValue) {
  std::ofstream(std::filesystem::temp_directory_path() / "armlab_replay_test.yaml")
      << "waypoints:\n  - {joints: [0, -30 deg, 30 deg, 0, 0], gripper: close}\n";
  const Parsed p =
      parse(R"(name: every step
event: pick_n_stack
levels: [1, 2]
regions:
  - {name: spot, box: {x: [100 mm, 200 mm], y: [100 mm, 200 mm]}}
steps:
  - pick: {colour: red, size: large, region: tag_box, order: farthest}
  - place: {at: [0.1, 0.2], yaw: 90 deg}
  - place: {tag: [1, 2]}
  - place: {on: {colour: blue}}
  - place: {region: spot}
  - stack: {colours: [red, green, blue], size: large, tag: 3}
  - sort: {by: colour, red: sort_small, blue: sort_large}
  - line_up: {colours: rainbow, size: small, from: [-60 mm, -120 mm], to: [-260 mm, -120 mm], spacing: 40 mm}
  - unstack: {region: tag_box, to: front}
  - move: {joints: [0, -30 deg, 30 deg, 0, 0]}
  - move: {tool: {position: [0, 250 mm, 100 mm], pitch: 90 deg}}
  - gripper: {action: close, effort: 0.5, width: 30 mm}
  - wait: 500 ms
  - repeat: {times: 3, steps: [pick: any, gripper: open]}
  - replay: {file: )" +
            (std::filesystem::temp_directory_path() / "armlab_replay_test.yaml").string() +
            R"(, speed: 0.5}
)");
  ASSERT_TRUE(p.diag.empty()) << p.all();
  const TaskFile& t = p.task;
  EXPECT_EQ(t.name, "every step");
  EXPECT_EQ(t.event, "pick_n_stack");
  EXPECT_EQ(t.levels, (std::vector<int>{1, 2}));
  ASSERT_EQ(t.steps.size(), 15u);
  ASSERT_NE(t.find_region("spot"), nullptr);
  EXPECT_TRUE(t.find_region("spot")->from_task);

  const auto& pick = action<PickStep>(t, 0);
  EXPECT_EQ(pick.block.colour, Colour::kRed);
  EXPECT_EQ(pick.block.size, Size::kLarge);
  EXPECT_EQ(pick.block.region, "tag_box");
  EXPECT_EQ(pick.order.by, PickOrder::By::kFarthest);
  EXPECT_EQ(t.steps[0].where.line, 7);
  EXPECT_EQ(t.steps[0].where.key_path, "steps[0].pick");

  const auto& at = std::get<PlaceAtPoint>(action<PlaceStep>(t, 1).target);
  EXPECT_NEAR(at.centre_m.z(), 0.019, 1e-12);  // half a large block when z is not written
  EXPECT_TRUE(at.target.solved);
  EXPECT_NEAR(*action<PlaceStep>(t, 1).yaw_rad, kPi / 2, 1e-12);
  EXPECT_EQ(std::get<PlaceOnTag>(action<PlaceStep>(t, 2).target).tag_ids, (std::vector<int>{1, 2}));
  EXPECT_EQ(std::get<PlaceOnBlock>(action<PlaceStep>(t, 3).target).block.colour, Colour::kBlue);
  EXPECT_EQ(std::get<PlaceInRegion>(action<PlaceStep>(t, 4).target).region, "spot");

  const auto& stack = action<StackStep>(t, 5);
  EXPECT_EQ(stack.colours, (std::vector<Colour>{Colour::kRed, Colour::kGreen, Colour::kBlue}));
  EXPECT_EQ(stack.height, 3);
  const auto& on_tag = std::get<PlaceOnTag>(stack.where);
  ASSERT_EQ(on_tag.targets.size(), 1u);
  EXPECT_NEAR(on_tag.targets[0].tool_world_m.z(), 2 * 0.038 + 0.019, 1e-12);  // the top block

  const auto& sort = action<SortStep>(t, 6);
  EXPECT_EQ(sort.by, SortStep::By::kColour);
  EXPECT_EQ(sort.region_by_colour[0], "sort_small");
  EXPECT_EQ(sort.region_by_colour[4], "sort_large");
  EXPECT_TRUE(sort.region_by_colour[1].empty());

  const auto& line = action<LineUpStep>(t, 7);
  EXPECT_EQ(line.order.size(), 6u);
  ASSERT_EQ(line.slots.size(), 6u);
  EXPECT_NEAR(line.slots[5].tool_world_m.x(), -0.26, 1e-9);
  EXPECT_NEAR(line.spacing_m, 0.04, 1e-12);

  EXPECT_EQ(action<UnstackStep>(t, 8).to_region, "front");
  const auto& joints = action<MoveStep>(t, 9);
  EXPECT_EQ(joints.kind, MoveStep::Kind::kJoints);
  EXPECT_NEAR(joints.joints_rad[1], -kPi / 6, 1e-12);
  const auto& tool = action<MoveStep>(t, 10);
  EXPECT_EQ(tool.kind, MoveStep::Kind::kToolPose);
  EXPECT_TRUE(tool.tool.solved);
  EXPECT_GT(tool.tool.clearance_m, 0.05);
  const auto& grip = action<GripperStep>(t, 11);
  EXPECT_FALSE(grip.open);
  EXPECT_NEAR(*grip.effort, 0.5, 1e-12);
  EXPECT_NEAR(*grip.width_m, 0.03, 1e-12);
  EXPECT_NEAR(action<WaitStep>(t, 12).duration_s, 0.5, 1e-12);
  const auto& repeat = action<RepeatStep>(t, 13);
  EXPECT_EQ(repeat.times, 3);
  ASSERT_EQ(repeat.steps.size(), 2u);
  EXPECT_NEAR(action<ReplayStep>(t, 14).speed, 0.5, 1e-12);
}

TEST(TaskFile, AFixedTargetCarriesAnIkSolutionThatReachesIt) {
  const Parsed p = parse(task_with("  - place: {at: [100 mm, 250 mm]}\n"));
  ASSERT_TRUE(p.diag.empty()) << p.all();
  const auto& at = std::get<PlaceAtPoint>(action<PlaceStep>(p.task, 0).target);
  ASSERT_TRUE(at.target.solved);
  EXPECT_TRUE(shipped().robot.within_limits(at.target.q_rad));
  EXPECT_GT(at.target.clearance_m, 0.0);
  EXPECT_LE(at.target.clearance_m,
            0.019 + 1e-9);  // the tool point is the lowest, at the block centre
}

TEST(TaskFile, RepeatsUnrollWithTheirPassInTheIndex) {
  const Parsed p =
      parse(task_with("  - move: home\n"
                      "  - repeat:\n"
                      "      times: 2\n"
                      "      steps:\n"
                      "        - pick: any\n"
                      "        - repeat: {times: 3, steps: [wait: 1 s]}\n"
                      "  - move: sleep\n"));
  ASSERT_TRUE(p.diag.empty()) << p.all();
  const auto plan = expand(p.task);
  ASSERT_EQ(plan.size(), 1u + 2u * (1u + 3u) + 1u);
  EXPECT_EQ(plan[0].index, "1");
  EXPECT_EQ(plan[1].index, "2#1.1");
  EXPECT_EQ(plan[2].index, "2#1.2#1.1");
  EXPECT_EQ(plan[5].index, "2#2.1");
  EXPECT_EQ(plan[9].index, "3");
  EXPECT_NE(describe(plan[1]).find("pick a block, nearest first"), std::string::npos)
      << describe(plan[1]);
}

// ---- mistakes, each at its place --------------------------------------------------------------

TEST(TaskFileErrors, AnUnknownColourNamesTheSixAndTheNearest) {
  expect_one(
      task_with("  - pick: {colour: gren}\n"),
      "t.yaml:3:20: steps[0].pick.colour: 'gren' is not one of: red, orange, yellow, green, blue, "
      "violet, purple (did you mean 'green'?)");
}

TEST(TaskFileErrors, AnUnknownSizeIsReportedAtItsValue) {
  expect_contains(task_with("  - pick: {size: medium}\n"),
                  "t.yaml:3:18: steps[0].pick.size:", "'medium' is not one of: large, small");
}

TEST(TaskFileErrors, AMisspeltKeyInAStepGetsADidYouMean) {
  expect_one(task_with("  - pick: {colur: red}\n"),
             "t.yaml:3:12: steps[0].pick.colur: unknown key 'colur' (did you mean 'colour'?)");
}

TEST(TaskFileErrors, AMisspeltStepGetsADidYouMeanAndTheListOfSteps) {
  const Parsed p = parse(task_with("  - pik: {colour: red}\n"));
  ASSERT_EQ(p.diag.size(), 2u) << p.all();
  EXPECT_EQ(p.diag.items()[0].str(),
            "t.yaml:3:5: steps[0].pik: unknown key 'pik' (did you mean 'pick'?)");
  EXPECT_EQ(p.diag.items()[1].str(),
            "t.yaml:3:5: steps[0]: a step is a mapping with one of: pick, place, "
            "stack, sort, line_up, unstack, move, gripper, wait, repeat, replay");
}

TEST(TaskFileErrors, TwoActionsInOneStepAreRefused) {
  expect_contains(task_with("  - {pick: any, wait: 1 s}\n"),
                  "t.yaml:3:5: steps[0]:", "one action per step, found 'pick' and 'wait'");
}

TEST(TaskFileErrors, AnUnknownRegionListsTheKnownOnesAndTheNearest) {
  expect_contains(
      task_with("  - place: {region: sort_smal}\n"), "t.yaml:3:21: steps[0].place.region:",
      "unknown region 'sort_smal' (did you mean 'sort_small'?); known regions: board, tag_box");
}

TEST(TaskFileErrors, AnUnknownTagListsTheBoardsTags) {
  expect_one(task_with("  - place: {tag: [1, 9]}\n"),
             "t.yaml:3:22: steps[0].place.tag[1]: no tag 9 on the board (config/board.yaml has 1, "
             "2, 3, 4)");
}

TEST(TaskFileErrors, ARepeatBeyondItsBoundIsRefused) {
  expect_one(task_with("  - repeat: {times: 1000, steps: [wait: 1 s]}\n"),
             "t.yaml:3:21: steps[0].repeat.times: 1000 is out of range [1, 100]");
}

TEST(TaskFileErrors, NestedRepeatsThatUnrollTooFarAreRefused) {
  expect_contains(
      task_with("  - repeat: {times: 100, steps: [repeat: {times: 100, steps: [wait: 1 s]}]}\n"),
      "t.yaml:3:3: steps:",
      "the steps unroll to 2001 steps, more than 2000: lower the repeat counts");
}

TEST(TaskFileErrors, APlaceOutOfReachIsRefusedAtItsPoint) {
  expect_contains(task_with("  - place: {at: [0, 600 mm, 100 mm]}\n"),
                  "t.yaml:3:17: steps[0].place.at:",
                  "the arm cannot reach (0.0, 600.0, 100.0) mm with any approach");
}

TEST(TaskFileErrors, AToolPoseOutOfReachAtItsPitchIsRefused) {
  expect_contains(task_with("  - move: {tool: {position: [0, 420 mm, 40 mm], pitch: 90 deg}}\n"),
                  "t.yaml:3:18: steps[0].move.tool:",
                  "the arm cannot reach the tool pose at (0.0, 420.0, 40.0) mm");
}

TEST(TaskFileErrors, JointsBeyondTheirLimitsNameTheJointAndItsLimits) {
  const auto& elbow = shipped().robot.joints[2];
  char expected[200];
  std::snprintf(expected, sizeof expected, "%s 170.0 deg is outside its limits [%.1f, %.1f] deg",
                elbow.name.c_str(), rad_to_deg(elbow.limits.min_rad),
                rad_to_deg(elbow.limits.max_rad));
  expect_one(task_with("  - move: {joints: [0, 0, 170 deg, 0, 0]}\n"),
             std::string("t.yaml:3:27: steps[0].move.joints[2]: ") + expected);
}

TEST(TaskFileErrors, AStackWithMoreColoursThanItsHeightIsRefused) {
  expect_contains(task_with("  - stack: {colours: [red, blue], height: 3, at: [0, 250 mm]}\n"),
                  "t.yaml:3:12:", "height 3 but 2 colours");
}

TEST(TaskFileErrors, ALineLongerThanItsSegmentIsRefusedAtItsSpacing) {
  expect_contains(task_with("  - line_up: {colours: rainbow, from: [0, 250 mm], to: [100 mm, 250 "
                            "mm], spacing: 50 mm}\n"),
                  "t.yaml:3:83: steps[0].line_up.spacing:",
                  "6 blocks at 50 mm need 250 mm, the segment is 100 mm");
}

TEST(TaskFileErrors, AMissingKeyIsReportedOnceAndNothingFollowsFromIt) {
  expect_one(task_with("  - line_up: {colours: rainbow, to: [0, 0]}\n"),
             "t.yaml:3:14: steps[0].line_up: missing required key 'from'");
}

TEST(TaskFileErrors, AMissingReplayFileIsRefused) {
  expect_contains(task_with("  - replay: {file: nowhere.yaml}\n"),
                  "t.yaml:3:20: steps[0].replay.file:", "no recorded waypoints at");
}

// A waypoints file next to nothing else, for the replay tests.
std::string waypoints_file(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path) << text;
  return path.string();
}

TEST(TaskFile, AReplayReadsItsWaypointsAndWhatTheGripperDoesAtEach) {
  const std::string file =
      waypoints_file("armlab_replay_read.yaml",
                     "waypoints:\n"
                     "  - {joints: [10 deg, -30 deg, 30 deg, 0, 0]}\n"
                     "  - {joints: [0.1, 0.2, 0.3, 0.4, 0.5], gripper: close}\n"
                     "  - {joints: [0, 0, 0, 0, 0], gripper: open}\n");
  const Parsed p = parse(task_with("  - replay: {file: " + file + ", speed: 0.25}\n"));
  ASSERT_TRUE(p.diag.empty()) << p.all();
  const auto& r = action<ReplayStep>(p.task, 0);
  EXPECT_DOUBLE_EQ(r.speed, 0.25);
  ASSERT_EQ(r.waypoints.size(), 3u);
  EXPECT_NEAR(r.waypoints[0].joints_rad[0], deg_to_rad(10.0), 1e-12);
  EXPECT_DOUBLE_EQ(r.waypoints[1].joints_rad[4], 0.5);
  EXPECT_FALSE(r.waypoints[0].close_gripper.has_value());
  EXPECT_EQ(r.waypoints[1].close_gripper, true);
  EXPECT_EQ(r.waypoints[2].close_gripper, false);
}

TEST(TaskFileErrors, AWaypointsFilesMistakesAreItsOwnWithLineAndColumn) {
  const std::string file = waypoints_file("armlab_replay_bad.yaml",
                                          "waypoints:\n"
                                          "  - {joints: [0, 0, 0, 0, 0]}\n"
                                          "  - {joints: [0, 0, 0, 0, 0], gripper: shut}\n"
                                          "  - {joints: [0, 300 deg, 0, 0, 0]}\n"
                                          "  - {jionts: [0, 0, 0, 0, 0]}\n");
  const Parsed p = parse(task_with("  - replay: {file: " + file + "}\n"));
  const std::string all = p.all();
  EXPECT_NE(all.find(file + ":3:40:"), std::string::npos) << all;  // shut: open or close
  EXPECT_NE(all.find("open"), std::string::npos) << all;
  EXPECT_NE(all.find(file + ":4:18:"), std::string::npos) << all;  // 300 deg
  EXPECT_NE(all.find("outside its limits"), std::string::npos) << all;
  EXPECT_NE(all.find("did you mean 'joints'"), std::string::npos) << all;
  const std::string empty = waypoints_file("armlab_replay_empty.yaml", "waypoints: []\n");
  const Parsed e = parse(task_with("  - replay: {file: " + empty + "}\n"));
  EXPECT_NE(e.all().find("no waypoints: record some"), std::string::npos) << e.all();
}

TEST(TaskFileErrors, EveryMistakeInOneFileIsReported) {
  const Parsed p =
      parse(task_with("  - pick: {colour: pink}\n"
                      "  - place: {region: nowhere}\n"
                      "  - wait: soon\n"));
  ASSERT_EQ(p.diag.size(), 3u) << p.all();
  EXPECT_EQ(p.diag.items()[0].line, 3);
  EXPECT_EQ(p.diag.items()[1].line, 4);
  EXPECT_EQ(p.diag.items()[2].line, 5);
}

TEST(TaskFileErrors, ARegionWithTwoShapesOrADuplicateNameIsRefused) {
  const Parsed p = parse(
      "name: t\nregions:\n"
      "  - {name: a, box: {x: [0, 1], y: [0, 1]}, tag: 1, radius: 10 mm}\n"
      "  - {name: front, half_plane: {point: [0, 0], normal: [1, 0]}}\n"
      "steps: [wait: 1 s]\n");
  ASSERT_EQ(p.diag.size(), 2u) << p.all();
  EXPECT_EQ(p.diag.items()[0].str().rfind("t.yaml:3:5: regions[0]: more than one shape", 0), 0u)
      << p.all();
  EXPECT_EQ(
      p.diag.items()[1].str().rfind("t.yaml:4:5: regions[1]: region 'front' is defined twice", 0),
      0u)
      << p.all();
}

// ---- refusals -----------------------------------------------------------------------------------

TEST(TaskFileRefusals, AFileOverOneMebibyteIsRefusedBeforeParsing) {
  std::string text = task_with("  - wait: 1 s\n");
  text += "# " + std::string(kMaxTaskFileBytes, 'x') + "\n";
  expect_contains(text, "t.yaml: ", "a task file may be at most 1 MiB");
}

TEST(TaskFileRefusals, AFileOverOneMebibyteOnDiskIsRefusedByItsSize) {
  const auto path = std::filesystem::temp_directory_path() / "armlab_big_task.yaml";
  std::ofstream(path) << task_with("  - wait: 1 s\n") << "# "
                      << std::string(2 * kMaxTaskFileBytes, 'x') << "\n";
  config::Diagnostics diag;
  (void)load_task_file(path, shipped().context, diag);
  ASSERT_EQ(diag.size(), 1u);
  EXPECT_NE(diag.items()[0].str().find(path.string() + ": the file is "), std::string::npos)
      << diag.items()[0].str();
  std::filesystem::remove(path);
}

std::string nested_lists(int depth) {
  return "name: t\nsteps: [wait: 1 s]\nextra: " +
         std::string(static_cast<std::size_t>(depth), '[') +
         std::string(static_cast<std::size_t>(depth), ']') + "\n";
}

TEST(TaskFileRefusals, NestingDeeperThan64IsRefusedAtTheLevelThatGoesTooDeep) {
  // The root mapping is level 1 and `extra`'s lists start at level 2: 63 lists reach 64.
  const Parsed ok = parse(nested_lists(63));
  ASSERT_EQ(ok.diag.size(), 1u) << ok.all();
  EXPECT_NE(ok.all().find("unknown key 'extra'"), std::string::npos) << ok.all();
  expect_contains(nested_lists(64), "t.yaml:3:71: ", "nesting is deeper than 64 levels");
  // Far deeper than yaml-cpp's own guard: still one clear message, no stack overflow.
  expect_contains(nested_lists(500000), "t.yaml:3:71: ", "nesting is deeper than 64 levels");
}

TEST(TaskFileRefusals, AliasesThatNestTooDeepWhenExpandedAreRefused) {
  std::string text = "name: t\nsteps: [wait: 1 s]\na0: &a0 [[[[[[[[[[1]]]]]]]]]]\n";
  for (int i = 1; i <= 7; ++i) {
    text += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [[[[[[[[[[*a" +
            std::to_string(i - 1) + "]]]]]]]]]]\n";
  }
  expect_contains(text, "t.yaml:9:", "nesting is deeper than 64 levels");
}

TEST(TaskFileRefusals, AYamlBombIsRefusedQuicklyWithoutExpandingIt) {
  // Nine levels of nine aliases each: 9^9 (387 million) nodes if walked, 100 lines of text.
  std::string text = "name: t\nsteps: [wait: 1 s]\nl0: &l0 [x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i <= 9; ++i) {
    const std::string prev = "*l" + std::to_string(i - 1);
    text += "l" + std::to_string(i) + ": &l" + std::to_string(i) + " [";
    for (int k = 0; k < 9; ++k) text += (k ? ", " : "") + prev;
    text += "]\n";
  }
  const auto start = std::chrono::steady_clock::now();
  const Parsed p = parse(text);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(p.diag.size(), 1u) << p.all();
  EXPECT_NE(p.all().find("expands to more than 20000 nodes"), std::string::npos) << p.all();
  EXPECT_EQ(p.diag.items()[0].line, 7) << p.all();  // l4: 9^5 nodes is the first over the budget
  EXPECT_LT(seconds, 5.0);  // generous: refusing reads a hundred lines, walking would take hours
}

TEST(TaskFileRefusals, ANulByteIsBinaryContentAtItsPosition) {
  expect_one(task_with("  - wait: 1 s\n  - wait: 2\0 s\n"s),
             "t.yaml:4:12: binary content (byte 0x0, NUL): a task file is UTF-8 text");
}

TEST(TaskFileRefusals, InvalidUtf8IsBinaryContentAtItsPosition) {
  expect_one(task_with("  - wait: 1 s  # caf\xc3\xa9 ok\n  - wait: \xff\n"),
             "t.yaml:4:11: binary content (byte 0xff, not UTF-8): a task file is UTF-8 text");
  expect_contains(task_with("  - wait: 1 s # \xe2\x82\n"),
                  "t.yaml:3:17: ", "not UTF-8");  // cut short
  expect_contains(task_with("  - wait: 1 s # \xc0\xaf\n"),
                  "t.yaml:3:17: ", "not UTF-8");  // overlong
}

TEST(TaskFileRefusals, ADocumentThatIsNotAMappingWithStepsIsRefused) {
  expect_one("- pick: any\n", "t.yaml:1:1: the document must be a mapping of key: value lines");
  expect_one("name: t\n", "t.yaml:1:1: missing required key 'steps'");
  expect_contains("name: t\nsteps: []\n",
                  "t.yaml:2:8: steps:", "no steps: a task needs at least one step");
  expect_contains("name: t\nsteps: {pick: any}\n", "t.yaml:2:8: steps:", "expected a list");
  expect_contains("", "t.yaml:1:1: ", "the document must be a mapping");
}

TEST(TaskFileRefusals, ASyntaxErrorIsReportedAtItsMark) {
  expect_contains(task_with("  - pick: {colour: red\n"), "t.yaml:4:1: ", "YAML syntax error");
}

// ---- regions and the shipped files ----------------------------------------------------------

TEST(TaskRegions, EachShapeContainsWhatItShould) {
  const TaskFile t = [] {
    TaskFile f;
    f.regions = shipped().context.board_regions;
    return f;
  }();
  ASSERT_NE(t.find_region("sort_small"), nullptr);
  EXPECT_TRUE(contains(*t.find_region("sort_small"), Vec2(-0.1, -0.1)));
  EXPECT_FALSE(contains(*t.find_region("sort_small"), Vec2(0.1, -0.1)));
  EXPECT_TRUE(contains(*t.find_region("sort_large"), Vec2(0.1, -0.1)));
  EXPECT_TRUE(contains(*t.find_region("front"), Vec2(0.3, 0.2)));
  EXPECT_FALSE(contains(*t.find_region("front"), Vec2(0.3, -0.01)));
  EXPECT_TRUE(contains(*t.find_region("around_tag_3"), Vec2(0.25 + 0.059, 0.275)));
  EXPECT_FALSE(contains(*t.find_region("around_tag_3"), Vec2(0.25 + 0.061, 0.275)));
}

TEST(TaskFile, TheShippedEventTasksCheckOutWithTheirLevels) {
  for (const char* name :
       {"pick_n_stack", "pick_n_sort", "line_em_up", "stack_em_high", "to_the_sky"}) {
    config::Diagnostics diag;
    const auto path = source_path(std::string("config/tasks/") + name + ".yaml");
    const TaskFile t = load_task_file(path, shipped().context, diag);
    std::string all;
    for (const auto& d : diag.items()) all += d.str() + "\n";
    EXPECT_TRUE(diag.empty()) << all;
    EXPECT_EQ(t.event, name);
    EXPECT_FALSE(t.levels.empty()) << name;
    EXPECT_FALSE(expand(t).empty()) << name;
  }
}

}  // namespace
