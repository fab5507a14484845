#include "armlab/sim_camera/world_camera.hpp"

#include "armlab/sim_camera/board_scene.hpp"
#include "armlab/sim_camera/camera_renderer.hpp"

namespace armlab::sim {

WorldRenderScene::WorldRenderScene(const World& world, const camera::BoardConfig& board,
                                   const Scene& scene)
    : world_(world) {
  const TagFamily family(board.tag_family);
  add_board(fixed_, board, family);
  scene.lighting.apply_to(fixed_);
  fixed_.depth_error = scene.depth_error;
}

void WorldRenderScene::fill_render_scene(TimePoint, RenderScene& scene) {
  scene.primitives.assign(fixed_.primitives.begin(), fixed_.primitives.end());
  if (scene.textures.size() != fixed_.textures.size()) scene.textures = fixed_.textures;
  scene.lights.assign(fixed_.lights.begin(), fixed_.lights.end());
  scene.ambient_intensity = fixed_.ambient_intensity;
  scene.ambient_colour_temperature_k = fixed_.ambient_colour_temperature_k;
  scene.background = fixed_.background;
  scene.depth_error = fixed_.depth_error;
  world_.append_render_primitives(scene);
}

camera::Snapshot take_scene_snapshot(const kinematics::RobotModel& robot, const Scene& scene,
                                     const camera::CameraConfig& camera,
                                     const camera::BoardConfig& board,
                                     const SceneSnapshotOptions& options) {
  WorldOptions world_options;
  world_options.initial_joints_rad = robot.sleep_rad;
  World world(robot, scene, world_options);
  world.step(options.settle);

  WorldRenderScene view(world, board, scene);
  RenderScene render;
  view.fill_render_scene(world.time(), render);
  RenderOptions render_options;
  render_options.seed = scene.seed;
  render_options.sensor_noise = options.sensor_noise;
  CameraRenderer renderer(camera, render_options);

  camera::Snapshot snapshot;
  renderer.render(render, scene.T_world_camera, world.time(), snapshot.frame);
  snapshot.truth = world_truth(world, scene);
  const auto q = world.arm().joint_positions_rad;
  snapshot.arm_joints_rad.assign(q.begin(), q.end());
  return snapshot;
}

camera::SnapshotTruth world_truth(const World& world, const Scene& scene) {
  camera::SnapshotTruth truth;
  truth.scene = scene.source.empty() ? scene.name : scene.source;
  truth.seed = scene.seed;
  truth.T_world_camera = scene.T_world_camera;
  for (std::size_t i = 0; i < world.block_count(); ++i) {
    const BlockState b = world.block(i);
    truth.blocks.push_back(camera::BlockTruth{"block" + std::to_string(i),
                                              std::string(colour_name(b.colour)),
                                              block_side_m(b.size), b.T_world_block});
  }
  return truth;
}

}  // namespace armlab::sim
