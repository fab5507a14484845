#pragma once
// What the vision tests share: the lab's config files and frames of the board rendered by the
// simulated camera (the real renderer; tags decoded by the real libapriltag).

#include <gtest/gtest.h>

#include "armlab/sim_camera/camera_renderer.hpp"
#include "armlab/vision/tag_detector.hpp"
#include "sim_camera/sim_test_scenes.hpp"
#include "support/property.hpp"

namespace armlab::vision::testing {

class BoardFrames : public ::testing::Test {
 protected:
  camera::CameraConfig camera =
      camera::load_camera_config(armlab::testing::source_path("config/camera.yaml"));
  camera::BoardConfig board =
      camera::load_board_config(armlab::testing::source_path("config/board.yaml"));
  sim::TagFamily family{board.tag_family};

  // A detector for config/board.yaml, built once for every test (libapriltag's decode table for
  // tagStandard41h12 takes about a second to build).
  static TagDetector& board_detector() {
    static TagDetector detector(
        camera::load_board_config(armlab::testing::source_path("config/board.yaml")));
    return detector;
  }

  // The board of `drawn` (board.yaml unless given) with `blocks` blocks and anything in `extra`,
  // seen from T_world_camera.
  camera::Frame render(const Transform& T_world_camera, std::uint64_t seed = 1, int blocks = 0,
                       const std::vector<sim::RenderPrimitive>& extra = {},
                       const camera::BoardConfig* drawn = nullptr) {
    sim::RenderScene scene = sim::testing::board_scene(drawn ? *drawn : board, family, blocks);
    scene.primitives.insert(scene.primitives.end(), extra.begin(), extra.end());
    sim::CameraRenderer renderer(camera, sim::RenderOptions{seed});
    camera::Frame frame;
    renderer.render(scene, T_world_camera, TimePoint{0}, frame);
    return frame;
  }
};

}  // namespace armlab::vision::testing
