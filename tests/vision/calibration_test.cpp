// Calibration on rendered frames: every scene of config/sim/ (through take_scene_snapshot, the
// MuJoCo world with its arm and blocks) and seeded random mounts about 1 m up recover the true
// camera pose; tag centres and board pixels go back into the world where board.yaml says; and
// what cannot give a sound pose is refused with a message that says what was seen and what to do.

#include "armlab/vision/calibration.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "armlab/core/errors.hpp"
#include "armlab/core/units.hpp"
#include "armlab/sim_camera/world_camera.hpp"
#include "armlab/vision/calibration_check.hpp"
#include "armlab/vision/projection.hpp"
#include "vision_fixture.hpp"

namespace armlab::vision {
namespace {

namespace fs = std::filesystem;
using testing::BoardFrames;

// Bounds on the simulated D435 at 1 m (noise 1.5 mm RMS at 1 m, corners within 0.5 px).
constexpr double kMaxPositionErrorM = 0.005;
constexpr double kMaxRotationErrorDeg = 0.3;
constexpr double kMaxPositionErrorThreeTagsM = 0.010;
constexpr double kMaxRotationErrorThreeTagsDeg = 0.5;
constexpr double kMaxRmsPx = 0.5;
constexpr double kMaxPositionErrorGridM = 0.003;  // issue 11's camera position bound
constexpr double kMaxPositionErrorUnrefinedIppeM = 0.010;
constexpr double kMaxTagXyOnPlaneM = 0.001;
constexpr double kMaxTagXyWithDepthM = 0.002;
constexpr double kMaxTagZWithDepthM = 0.0035;

bool mentions(const std::string& message, const std::string& part) {
  return message.find(part) != std::string::npos;
}

class CalibrationTest : public BoardFrames {
 protected:
  kinematics::RobotModel robot =
      kinematics::load_robot_model(armlab::testing::source_path("config/rx200.yaml"));
  TagDetector& detector = board_detector();
  TagDetections found;

  Result<ExtrinsicCalibration> calibrate(const camera::Frame& frame,
                                         const CalibrationOptions& options = {}) {
    detector.detect(frame, found);
    return calibrate_extrinsics(found, board, frame, options);
  }

  sim::Scene scene(const fs::path& path, std::optional<std::uint64_t> seed = std::nullopt) {
    config::Diagnostics diag;
    sim::Scene s = sim::load_scene(path, seed, diag);
    diag.throw_if_any();
    return s;
  }

  // Board tags the camera cannot see whole: a block of the truth lies on it (any overlap with the
  // printed tag, 45 mm across) or part of the printed tag is out of the image.
  std::vector<int> hidden_tags(const camera::SnapshotTruth& truth,
                               const camera::Intrinsics& k) const {
    std::vector<int> ids;
    for (const auto& tag : board.tags) {
      camera::TagConfig printed = tag;
      printed.size_m = 0.045;
      const auto corners = camera::tag_corners_world(printed);
      if (!std::all_of(corners.begin(), corners.end(), [&](const Vec3& c) {
            const auto px = world_to_pixel(c, k, truth.T_world_camera);
            return px && in_image(*px, k);
          })) {
        ids.push_back(tag.id);
        continue;
      }
      for (const auto& b : truth.blocks) {
        const Vec3 d = b.T_world_block.translation() - tag.T_world_tag.translation();
        const double reach = b.size_m / std::sqrt(2.0) + 0.0225;
        if (std::abs(d.x()) < reach && std::abs(d.y()) < reach) {
          ids.push_back(tag.id);
          break;
        }
      }
    }
    return ids;
  }

  // The frame's depth with the scene's depth error plane (known to the simulator, what a D435's
  // own calibration leaves: offset and tilt) taken out, so what remains is the noise and the
  // disparity steps.
  static camera::Frame without_depth_plane(const camera::Frame& frame,
                                           const sim::RenderDepthError& e) {
    camera::Frame flat = frame;
    const camera::Intrinsics& k = frame.intrinsics;
    const double tx = std::tan(e.tilt_x_rad) / k.fx_px, ty = std::tan(e.tilt_y_rad) / k.fy_px;
    for (int v = 0; v < flat.depth_mm.rows; ++v) {
      auto* row = flat.depth_mm.ptr<std::uint16_t>(v);
      for (int u = 0; u < flat.depth_mm.cols; ++u) {
        if (row[u] == 0) continue;
        const double read_m = row[u] * camera::kDepthUnitM;
        const double z_m = (read_m - e.offset_m) / (1.0 + tx * (u - k.cx_px) + ty * (v - k.cy_px));
        row[u] = static_cast<std::uint16_t>(
            std::clamp(std::lround(z_m / camera::kDepthUnitM), 1L, 65535L));
      }
    }
    return flat;
  }

  // Calibrates a snapshot and checks it against its truth; returns the figures for the log. Every
  // tag in view and not covered by a block must be used; with one covered, three tags fix the pose
  // less well. The raw depth at the tags is off by the scene's depth error plane (up to 15 mm and
  // 1.2 deg), which the calibration's gross-error check (40 mm) lets through; the depth checks
  // are made once the known plane is taken out, so a wrong depth scale or tag size still fails
  // them.
  std::string expect_accurate(const camera::Snapshot& snap, const sim::RenderDepthError& plane) {
    const auto cal = calibrate(snap.frame);
    if (!cal) {
      ADD_FAILURE() << cal.error().message;
      return "refused";
    }
    const std::vector<int> hidden = hidden_tags(snap.truth, snap.frame.intrinsics);
    for (const auto& tag : board.tags) {
      if (found.find(tag.id) == nullptr) {
        EXPECT_NE(std::find(hidden.begin(), hidden.end(), tag.id), hidden.end())
            << "tag " << tag.id << " was missed in view with no block on it; it projects to "
            << world_to_pixel(tag.T_world_tag.translation(), snap.frame.intrinsics,
                              snap.truth.T_world_camera)
                   .value_or(Eigen::Vector2d::Constant(-1))
                   .transpose();
      }
    }
    const bool all_tags = cal->tags_used == static_cast<int>(board.tags.size());
    const PoseError e = pose_error(cal->T_world_camera, snap.truth.T_world_camera);
    EXPECT_LT(e.position_m, all_tags ? kMaxPositionErrorM : kMaxPositionErrorThreeTagsM);
    EXPECT_LT(rad_to_deg(e.rotation_rad),
              all_tags ? kMaxRotationErrorDeg : kMaxRotationErrorThreeTagsDeg);
    EXPECT_LT(cal->reprojection_rms_px, kMaxRmsPx) << [&] {
      std::string per_tag;
      for (const auto& t : cal->tags)
        per_tag += " tag " + std::to_string(t.id) + ": " + std::to_string(t.reprojection_rms_px);
      return per_tag;
    }();
    EXPECT_TRUE(cal->depth_disagreement_mm.has_value());
    const camera::Frame flat = without_depth_plane(snap.frame, plane);
    const auto flat_cal = calibrate_extrinsics(found, board, flat);
    if (!flat_cal) {
      ADD_FAILURE() << flat_cal.error().message;
      return "refused without the depth plane";
    }
    EXPECT_TRUE(flat_cal->T_world_camera.isApprox(cal->T_world_camera, 0.0));
    EXPECT_LT(flat_cal->depth_disagreement_mm.value_or(1e9), 4.0)
        << "raw " << cal->depth_disagreement_mm.value_or(-1) << " mm";
    const TagCentreCheck tags = check_tag_centres(*flat_cal, found, board, flat);
    EXPECT_EQ(static_cast<int>(tags.tags.size()), cal->tags_used);
    EXPECT_LT(tags.max_xy_on_plane_m, kMaxTagXyOnPlaneM);
    EXPECT_LT(tags.max_xy_with_depth_m, kMaxTagXyWithDepthM);
    EXPECT_LT(tags.max_z_with_depth_m, kMaxTagZWithDepthM);
    char line[300];
    std::snprintf(
        line, sizeof line,
        "position %.2f mm, rotation %.3f deg, RMS %.3f px, tags %d, tag centres xy %.2f mm (plane) "
        "%.2f mm (depth), z %.2f mm; depth at the tags %.1f mm raw, %.1f mm without its plane",
        e.position_m * 1e3, rad_to_deg(e.rotation_rad), cal->reprojection_rms_px, cal->tags_used,
        tags.max_xy_on_plane_m * 1e3, tags.max_xy_with_depth_m * 1e3, tags.max_z_with_depth_m * 1e3,
        cal->depth_disagreement_mm.value_or(-1), flat_cal->depth_disagreement_mm.value_or(-1));
    return line;
  }
};

TEST_F(CalibrationTest, EverySimSceneCalibratesCloseToItsTrueCameraPose) {
  std::vector<fs::path> scenes;
  for (const auto& entry : fs::directory_iterator(armlab::testing::source_path("config/sim"))) {
    if (entry.path().extension() == ".yaml") scenes.push_back(entry.path());
  }
  std::sort(scenes.begin(), scenes.end());
  ASSERT_GE(scenes.size(), 5u);
  for (const fs::path& path : scenes) {
    SCOPED_TRACE(path.filename().string());
    const sim::Scene s = scene(path);
    const camera::Snapshot snap = sim::take_scene_snapshot(robot, s, camera, board);
    std::cout << path.stem().string() << ": " << expect_accurate(snap, s.depth_error) << "\n";
  }
}

TEST_F(CalibrationTest, SeededRandomMountsAboutOneMetreUpCalibrateCloseToTheTruth) {
  const auto seed = armlab::testing::property_seed();
  const fs::path path = armlab::testing::source_path("config/sim/pick_n_stack.yaml");
  for (std::uint64_t i = 0; i < armlab::testing::property_count(4); ++i) {
    sim::Scene s = scene(path, seed + i);
    s.T_world_camera = random_camera_mount(seed + i, board);
    SCOPED_TRACE("seed " + std::to_string(seed) + " case " + std::to_string(i));
    const camera::Snapshot snap = sim::take_scene_snapshot(robot, s, camera, board);
    std::cout << "mount " << i << ": " << expect_accurate(snap, s.depth_error) << "\n";
  }
}

TEST_F(CalibrationTest, BoardPixelsWithTheirDepthLandOnTheBoardPlaneWithinTheDepthNoise) {
  const Transform truth = sim::testing::lab_camera_pose(6.0, -4.0, 1.02);
  const camera::Frame frame = render(truth, 7);
  const auto cal = calibrate(frame);
  ASSERT_TRUE(cal) << cal.error().message;
  double sum = 0.0, sum_sq = 0.0, xy_sq = 0.0;
  int n = 0;
  for (int v = 4; v < frame.depth_mm.rows; v += 8) {
    for (int u = 4; u < frame.depth_mm.cols; u += 8) {
      const auto on_board = pixel_to_world_plane(u, v, 0.0, frame.intrinsics, truth);
      if (!on_board || on_board->x() < board.x_min_m || on_board->x() > board.x_max_m ||
          on_board->y() < board.y_min_m || on_board->y() > board.y_max_m) {
        continue;
      }
      const auto p = pixel_to_world(u, v, frame.depth_mm.at<std::uint16_t>(v, u), frame.intrinsics,
                                    cal->T_world_camera);
      if (!p) continue;
      sum += p->z();
      sum_sq += p->z() * p->z();
      xy_sq += (p->head<2>() - on_board->head<2>()).squaredNorm();
      ++n;
    }
  }
  ASSERT_GT(n, 3000);
  const double mean = sum / n, rms = std::sqrt(sum_sq / n), xy_rms = std::sqrt(xy_sq / n);
  std::cout << n << " board pixels: z mean " << mean * 1e3 << " mm, RMS " << rms * 1e3
            << " mm; xy RMS " << xy_rms * 1e3 << " mm\n";
  // The depth noise at 1 m is 1.5 mm RMS (camera.yaml) and depth is rounded to 1 mm.
  EXPECT_LT(std::abs(mean), 0.0005);
  EXPECT_LT(rms, 0.0025);
  EXPECT_LT(xy_rms, 0.002);
}

TEST_F(CalibrationTest, AnL515At1280x720CalibratesAsWell) {
  camera.intrinsics = camera::Intrinsics{1280, 720, 902.0, 902.0, 639.5, 359.5, {}};
  const Transform truth = random_camera_mount(31, board);
  const camera::Frame frame = render(truth, 15, 12);
  const auto cal = calibrate(frame);
  ASSERT_TRUE(cal) << cal.error().message;
  EXPECT_EQ(cal->tags_used, 4);
  const PoseError e = pose_error(cal->T_world_camera, truth);
  EXPECT_LT(e.position_m, kMaxPositionErrorM);
  EXPECT_LT(rad_to_deg(e.rotation_rad), kMaxRotationErrorDeg);
  EXPECT_LT(cal->reprojection_rms_px, kMaxRmsPx);
  EXPECT_LT(check_tag_centres(*cal, found, board, frame).max_xy_on_plane_m, kMaxTagXyOnPlaneM);
  std::cout << "1280x720: position " << e.position_m * 1e3 << " mm, rotation "
            << rad_to_deg(e.rotation_rad) << " deg, RMS " << cal->reprojection_rms_px << " px\n";
}

TEST_F(CalibrationTest, ThreeTagsAreEnoughWhenOneIsCovered) {
  const auto& tag = *board.find_tag(3);
  const camera::Frame frame =
      render(sim::testing::lab_camera_pose(), 8, 0,
             {sim::testing::block(sim::BlockColour::kRed, 0.038,
                                  tag.T_world_tag.translation() + Vec3(0, 0, 0.019))});
  const auto cal = calibrate(frame);
  ASSERT_TRUE(cal) << cal.error().message;
  EXPECT_EQ(cal->tags_used, 3);
  EXPECT_LT(pose_error(cal->T_world_camera, sim::testing::lab_camera_pose()).position_m,
            kMaxPositionErrorThreeTagsM);
}

TEST_F(CalibrationTest, TwoTagsAndTheGridLinesFixThePoseAndTheTagsAloneAreRefused) {
  std::vector<sim::RenderPrimitive> covers;
  for (int id : {2, 4}) {
    covers.push_back(
        sim::testing::block(sim::BlockColour::kBlue, 0.038,
                            board.find_tag(id)->T_world_tag.translation() + Vec3(0, 0, 0.019)));
  }
  const Transform truth = random_camera_mount(31, board);
  const camera::Frame frame = render(truth, 9, 0, covers);
  const auto cal = calibrate(frame);
  ASSERT_TRUE(cal) << cal.error().message;
  EXPECT_EQ(cal->tags_used, 2);
  EXPECT_GT(cal->grid_points, CalibrationOptions{}.grid.min_points);
  EXPECT_LT(cal->grid_rms_px, kMaxRmsPx);
  EXPECT_LT(pose_error(cal->T_world_camera, truth).position_m, kMaxPositionErrorGridM);

  CalibrationOptions tags_alone;
  tags_alone.grid.pitch_m = 0.0;
  const auto refused = calibrate(frame, tags_alone);
  ASSERT_FALSE(refused);
  const std::string& m = refused.error().message;
  EXPECT_TRUE(mentions(m, "saw 2 of the board's 4 tags")) << m;
  EXPECT_TRUE(mentions(m, "missing: 2, 4")) << m;
  EXPECT_TRUE(mentions(m, "at least 3")) << m;
  EXPECT_TRUE(mentions(m, "Uncover")) << m;
}

TEST_F(CalibrationTest, OccludedTagsAreRefusedSayingWhichAreMissingAndWhatToDo) {
  std::vector<sim::RenderPrimitive> covers;
  for (int id : {2, 3, 4}) {
    covers.push_back(
        sim::testing::block(sim::BlockColour::kBlue, 0.038,
                            board.find_tag(id)->T_world_tag.translation() + Vec3(0, 0, 0.019)));
  }
  const auto cal = calibrate(render(sim::testing::lab_camera_pose(), 9, 0, covers));
  ASSERT_FALSE(cal);
  const std::string& m = cal.error().message;
  EXPECT_TRUE(mentions(m, "saw 1 of the board's 4 tags")) << m;
  EXPECT_TRUE(mentions(m, "missing: 2, 3, 4")) << m;
  EXPECT_TRUE(mentions(m, "at least 2")) << m;
  EXPECT_TRUE(mentions(m, "Uncover")) << m;
}

TEST_F(CalibrationTest, ABoardWithoutGridLinesCalibratesOnItsTagsAndRefusesTwo) {
  sim::RenderScene scene = sim::testing::board_scene(board, family, 0);
  for (auto& p : scene.primitives) p.grid.pitch_m = 0.0;
  sim::CameraRenderer renderer(camera, sim::RenderOptions{5});
  camera::Frame frame;
  renderer.render(scene, sim::testing::lab_camera_pose(), TimePoint{0}, frame);
  const auto cal = calibrate(frame);
  ASSERT_TRUE(cal) << cal.error().message;
  EXPECT_EQ(cal->tags_used, 4);
  EXPECT_EQ(cal->grid_points, 0);  // nothing found: the tags' pose, as it was

  TagDetections two = found;
  two.tags.resize(2);
  const auto refused = calibrate_extrinsics(two, board, frame);
  ASSERT_FALSE(refused);
  EXPECT_TRUE(mentions(refused.error().message, "grid lines")) << refused.error().message;
}

TEST_F(CalibrationTest, ABoardYamlWithAWrongTagIdIsRefused) {
  const fs::path dir = fs::temp_directory_path() / ("armlab_vision_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ifstream in(armlab::testing::source_path("config/board.yaml"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string from = "{id: 4,";
  ASSERT_NE(text.find(from), std::string::npos);
  text.replace(text.find(from), from.size(), "{id: 7,");
  std::ofstream(dir / "board.yaml") << text;
  const camera::BoardConfig wrong = camera::load_board_config(dir / "board.yaml");
  fs::remove_all(dir);

  const camera::Frame frame = render(sim::testing::lab_camera_pose(), 10);
  TagDetector wrong_detector(wrong);
  wrong_detector.detect(frame, found);
  const auto cal = calibrate_extrinsics(found, wrong, frame);
  ASSERT_FALSE(cal);
  const std::string& m = cal.error().message;
  EXPECT_TRUE(
      mentions(m, "decoded tag id(s) 4 that board.yaml does not list (its ids: 1, 2, 3, 7)"))
      << m;
  EXPECT_TRUE(mentions(m, "missing: 7")) << m;
}

TEST_F(CalibrationTest, TagsSwappedInTheTableAreRefusedByTheirReprojectionError) {
  camera::BoardConfig swapped = board;
  std::swap(swapped.tags[2].id, swapped.tags[3].id);
  const camera::Frame frame = render(sim::testing::lab_camera_pose(), 11);
  detector.detect(frame, found);
  const auto cal = calibrate_extrinsics(found, swapped, frame);
  ASSERT_FALSE(cal);
  EXPECT_TRUE(mentions(cal.error().message, "do not fit one camera pose")) << cal.error().message;
}

TEST_F(CalibrationTest, ADepthImageThatDisagreesWithThePoseIsRefused) {
  camera::Frame frame = render(sim::testing::lab_camera_pose(), 12);
  frame.depth_mm *= 1.1;  // a depth scale 10 % off: about 100 mm at the board
  const auto cal = calibrate(frame);
  ASSERT_FALSE(cal);
  EXPECT_TRUE(mentions(cal.error().message, "depth image disagrees")) << cal.error().message;
  CalibrationOptions no_depth_check;
  no_depth_check.max_depth_disagreement_mm = 0.0;
  const auto unchecked = calibrate(frame, no_depth_check);
  ASSERT_TRUE(unchecked) << unchecked.error().message;
  EXPECT_GT(*unchecked->depth_disagreement_mm, 80.0);
}

TEST_F(CalibrationTest, RaisedTagsAreSolvedWithSqpnpAndRefusedByIppe) {
  camera::BoardConfig raised = board;
  raised.tags[1].T_world_tag.translation().z() = 0.15;
  raised.tags[3].T_world_tag.translation().z() = 0.15;
  const Transform truth = sim::testing::lab_camera_pose();
  const camera::Frame frame = render(truth, 13, 0, {}, &raised);
  TagDetector raised_detector(raised);
  raised_detector.detect(frame, found);
  const auto cal = calibrate_extrinsics(found, raised, frame);
  ASSERT_TRUE(cal) << cal.error().message;
  EXPECT_EQ(cal->tags_used, 4);
  EXPECT_LT(pose_error(cal->T_world_camera, truth).position_m, kMaxPositionErrorM);
  CalibrationOptions ippe;
  ippe.solver = PnpSolver::kIppe;
  const auto refused = calibrate_extrinsics(found, raised, frame, ippe);
  ASSERT_FALSE(refused);
  EXPECT_TRUE(mentions(refused.error().message, "one plane")) << refused.error().message;
}

TEST_F(CalibrationTest, EverySolverFindsTheSamePoseOnTheBoard) {
  const Transform truth = sim::testing::lab_camera_pose(3.0, 5.0, 0.98);
  const camera::Frame frame = render(truth, 14);
  for (const PnpSolver solver : {PnpSolver::kIppe, PnpSolver::kSqpnp, PnpSolver::kIterative}) {
    for (const bool refine : {false, true}) {
      CalibrationOptions options;
      options.solver = solver;
      options.refine_lm = refine;
      const auto cal = calibrate(frame, options);
      ASSERT_TRUE(cal) << cal.error().message;
      const PoseError e = pose_error(cal->T_world_camera, truth);
      // IPPE takes its pose from the homography fitted to the corners (an algebraic fit), not
      // from their reprojection error; with the lens's corners, each off by its own residual
      // after undistortion, its unrefined pose lands 8 mm from the truth here, and the refinement
      // (on by default, what calibrate uses) brings it to the others' 0.6 mm.
      const double limit_m = solver == PnpSolver::kIppe && !refine ? kMaxPositionErrorUnrefinedIppeM
                                                                   : kMaxPositionErrorM;
      EXPECT_LT(e.position_m, limit_m) << static_cast<int>(solver) << " refine " << refine;
      EXPECT_LT(cal->reprojection_rms_px, kMaxRmsPx);
    }
  }
}

TEST_F(CalibrationTest, PoseErrorMeasuresDistanceAndAngle) {
  const Transform a = sim::testing::lab_camera_pose();
  Transform b = a * make_transform(rotation_rpy(0.0, deg_to_rad(2.0), 0.0), Vec3(0.0, 0.0, 0.0));
  b.translation() += Vec3(0.003, -0.004, 0.0);
  const PoseError e = pose_error(b, a);
  EXPECT_NEAR(e.position_m, 0.005, 1e-12);
  EXPECT_NEAR(rad_to_deg(e.rotation_rad), 2.0, 1e-9);
}

TEST_F(CalibrationTest, RandomMountsAreAboutOneMetreUpLookingDownAtTheTagsAndRepeatForASeed) {
  Vec3 middle = Vec3::Zero();
  for (const auto& tag : board.tags)
    middle += tag.T_world_tag.translation() / static_cast<double>(board.tags.size());
  for (std::uint64_t seed = 0; seed < 50; ++seed) {
    const Transform T = random_camera_mount(seed, board);
    EXPECT_TRUE(T.isApprox(random_camera_mount(seed, board), 0.0));
    EXPECT_GE(T.translation().z(), 0.95);
    EXPECT_LE(T.translation().z(), 1.05);
    const double tilt = rad_to_deg(std::acos(-T.linear().col(2).z()));
    EXPECT_GE(tilt, 2.0 - 1e-9);
    EXPECT_LE(tilt, 8.0 + 1e-9);
    const auto hit = pixel_to_world_plane(camera.intrinsics.cx_px, camera.intrinsics.cy_px, 0.0,
                                          camera.intrinsics, T);
    ASSERT_TRUE(hit.has_value());
    EXPECT_LE((*hit - middle).head<2>().cwiseAbs().maxCoeff(), 0.03 + 1e-9);
  }
  EXPECT_FALSE(random_camera_mount(1, board).isApprox(random_camera_mount(2, board), 1e-6));
}

TEST_F(CalibrationTest, BadOptionsAreRefused) {
  CalibrationOptions options;
  options.min_tags = 0;
  EXPECT_THROW((void)calibrate_extrinsics(found, board, camera.intrinsics, options), ArmlabError);
  options = {};
  options.depth_window_px = 20;
  EXPECT_THROW((void)calibrate_extrinsics(found, board, camera.intrinsics, options), ArmlabError);
}

}  // namespace
}  // namespace armlab::vision
