#pragma once
// The camera's view of the MuJoCo world: WorldRenderScene turns a World into render scenes (the
// board and its tags from config/board.yaml, the scene's lighting and depth error, every geom of
// the world at its current pose), and take_scene_snapshot renders one scene file's cell into the
// snapshot layout (camera/snapshot.hpp) with its ground truth. `armlabd sim snapshot` is a thin
// wrapper of it.
//
// Not realtime-safe at set-up (textures, the world model); fill_render_scene() allocates only
// while the scene's vectors grow. Throws ArmlabError/ConfigError at set-up.

#include "armlab/camera/board.hpp"
#include "armlab/camera/camera_config.hpp"
#include "armlab/camera/snapshot.hpp"
#include "armlab/kinematics/robot_model.hpp"
#include "armlab/sim_camera/apriltag_texture.hpp"
#include "armlab/sim_camera/sim_camera_source.hpp"
#include "armlab/world/scene.hpp"
#include "armlab/world/world.hpp"

namespace armlab::sim {

class WorldRenderScene final : public RenderSceneProvider {
 public:
  // Keeps a reference to `world`, which must outlive this object; copies what it needs of `scene`
  // (its lighting, brightness applied, and its depth error).
  WorldRenderScene(const World& world, const camera::BoardConfig& board, const Scene& scene);
  // Replaces `scene` with the board, the lights and the world's geoms as they are now (the world
  // is stepped by its owner; `now` is not used to move anything).
  void fill_render_scene(TimePoint now, RenderScene& scene) override;

 private:
  const World& world_;
  RenderScene fixed_;  // board, tags and lights, built once
};

// The ground truth of a snapshot of `world` as it is now: the scene's camera pose and every
// block's pose, colour and size, named "block<i>" in scene order.
camera::SnapshotTruth world_truth(const World& world, const Scene& scene);

struct SceneSnapshotOptions {
  Duration settle{0};  // physics time before the picture (no servo drives the arm: it is limp)
  bool sensor_noise = true;
};

// Builds the world of `scene` (arm at its sleep pose), runs it for options.settle and renders the
// scene's camera (scene.T_world_camera, noise seeded with scene.seed); the truth holds the camera
// pose and every block's pose and name ("block<i>" in scene order), colour and size.
camera::Snapshot take_scene_snapshot(const kinematics::RobotModel& robot, const Scene& scene,
                                     const camera::CameraConfig& camera,
                                     const camera::BoardConfig& board,
                                     const SceneSnapshotOptions& options = {});

}  // namespace armlab::sim
