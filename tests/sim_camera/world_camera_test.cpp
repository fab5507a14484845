#include "armlab/sim_camera/world_camera.hpp"

#include <gtest/gtest.h>

#include "support/property.hpp"

namespace armlab::sim {
namespace {

class WorldCamera : public ::testing::Test {
 protected:
  kinematics::RobotModel robot =
      kinematics::load_robot_model(armlab::testing::source_path("config/rx200.yaml"));
  camera::CameraConfig camera =
      camera::load_camera_config(armlab::testing::source_path("config/camera.yaml"));
  camera::BoardConfig board =
      camera::load_board_config(armlab::testing::source_path("config/board.yaml"));

  Scene scene(const std::string& name) {
    config::Diagnostics diag;
    Scene s = load_scene(armlab::testing::source_path("config/sim/" + name + ".yaml"), std::nullopt,
                         diag);
    diag.throw_if_any();
    return s;
  }
};

TEST_F(WorldCamera, ASceneSnapshotShowsEveryBlockWhereTheTruthSaysItIs) {
  const Scene s = scene("pick_n_sort");
  ASSERT_FALSE(s.blocks.empty());
  SceneSnapshotOptions options;
  options.sensor_noise = false;
  const camera::Snapshot snap = take_scene_snapshot(robot, s, camera, board, options);
  EXPECT_TRUE(snap.frame.matches(camera.intrinsics));
  EXPECT_TRUE(snap.truth.T_world_camera.isApprox(s.T_world_camera, 1e-12));
  EXPECT_EQ(snap.truth.seed, s.seed);
  ASSERT_EQ(snap.truth.blocks.size(), s.blocks.size());
  const Transform T_camera_world = s.T_world_camera.inverse();
  int seen = 0;
  for (std::size_t i = 0; i < s.blocks.size(); ++i) {
    const camera::BlockTruth& b = snap.truth.blocks[i];
    EXPECT_EQ(b.colour, colour_name(s.blocks[i].colour));
    EXPECT_DOUBLE_EQ(b.size_m, block_side_m(s.blocks[i].size));
    EXPECT_TRUE(b.T_world_block.isApprox(s.blocks[i].T_world_block, 1e-9)) << b.name;
    // The middle of the block's top face, seen at its own depth (unless the arm hides it).
    const Vec3 top = b.T_world_block * Vec3(0, 0, 0.5 * b.size_m);
    const Vec3 p = T_camera_world * top;
    const auto px = camera.intrinsics.project(p);
    ASSERT_TRUE(px.has_value());
    const int u = static_cast<int>(std::lround(px->x())),
              v = static_cast<int>(std::lround(px->y()));
    if (u < 0 || v < 0 || u >= camera.intrinsics.width_px || v >= camera.intrinsics.height_px)
      continue;
    const double depth_mm = snap.frame.depth_mm.at<std::uint16_t>(v, u);
    if (std::abs(depth_mm - p.z() * 1000.0) <= 2.0) ++seen;
  }
  EXPECT_GE(seen, static_cast<int>(s.blocks.size()) - 1) << "at most one block hidden by the arm";
}

TEST_F(WorldCamera, TheSimulatedCameraFollowsTheWorldAsItSteps) {
  Scene s;
  s.blocks.push_back(
      {BlockColour::kRed, BlockSize::kLarge, translation(Vec3(0.0, 0.2, 0.1))});  // in the air
  s.T_world_camera = make_transform(rotation_rpy(kPi, 0.0, 0.0), Vec3(0.0, 0.2, 1.0));
  World world(s.blocks);
  WorldRenderScene view(world, board, s);
  SimCameraSource source(camera, s.T_world_camera, view, RenderOptions{1, 4, 24, false});
  camera::Frame before, after;
  ASSERT_EQ(source.grab(TimePoint{0}, before), camera::GrabResult::kFrame);
  world.step(from_seconds(1.0));  // the block falls onto the board
  ASSERT_EQ(source.grab(from_seconds(1.0), after), camera::GrabResult::kFrame);
  const int u = static_cast<int>(std::lround(camera.intrinsics.cx_px));
  const int v = static_cast<int>(std::lround(camera.intrinsics.cy_px));
  EXPECT_NEAR(before.depth_mm.at<std::uint16_t>(v, u), 1000.0 - 119.0, 2.0);
  EXPECT_NEAR(after.depth_mm.at<std::uint16_t>(v, u), 1000.0 - 38.0, 2.0);
}

}  // namespace
}  // namespace armlab::sim
