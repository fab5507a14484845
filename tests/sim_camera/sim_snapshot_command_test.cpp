// `armlabd sim snapshot` as people run it: it writes the snapshot layout for a scene, the replay
// source reads it, and a bad scene name is a message and a failing exit code, not a crash.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "armlab/camera/replay_source.hpp"
#include "armlab/camera/snapshot.hpp"
#include "support/property.hpp"

namespace armlab::sim {
namespace {
namespace fs = std::filesystem;

int run(const std::string& args) {
  const std::string command = std::string(ARMLABD_PATH) + " " + args + " > /dev/null 2>&1";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(SimSnapshotCommand, WritesTheSnapshotOfAScene) {
  const fs::path out = fs::temp_directory_path() / "armlab_sim_snapshot_command_test";
  fs::remove_all(out);
  ASSERT_EQ(run("sim snapshot --scene pick_n_sort --seed 3 --out " + out.string() + " --config " +
                armlab::testing::source_path("config")),
            0);
  auto snap = camera::read_snapshot(out);
  ASSERT_TRUE(snap.ok()) << snap.error().message;
  EXPECT_EQ(snap->frame.color_bgr.cols, 640);
  EXPECT_EQ(snap->frame.depth_mm.rows, 480);
  EXPECT_EQ(snap->truth.seed, 3u);
  EXPECT_GE(snap->truth.blocks.size(), 6u);  // pick_n_sort places 6 to 9 blocks
  EXPECT_GT(cv::countNonZero(snap->frame.depth_mm), 640 * 480 / 2);
  camera::ReplaySource replay(out);
  camera::Frame f;
  EXPECT_EQ(replay.grab(TimePoint{0}, f), camera::GrabResult::kFrame);
  fs::remove_all(out);
}

TEST(SimSnapshotCommand, PrintsTheScenesLightAndDepthErrorDrawnFromTheSeed) {
  const fs::path out = fs::temp_directory_path() / "armlab_sim_snapshot_command_light";
  const auto output = [&](int seed) {
    const std::string command = std::string(ARMLABD_PATH) + " sim snapshot --scene pick_n_stack " +
                                "--seed " + std::to_string(seed) + " --out " + out.string() +
                                " --config " + armlab::testing::source_path("config") + " 2>&1";
    std::string text;
    FILE* pipe = popen(command.c_str(), "r");
    if (pipe == nullptr) return text;
    char buffer[512];
    while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) text += buffer;
    pclose(pipe);
    return text;
  };
  const std::string one = output(1), two = output(2);
  fs::remove_all(out);
  EXPECT_NE(one.find("light and camera: brightness "), std::string::npos) << one;
  EXPECT_NE(one.find(" K at azimuth "), std::string::npos) << one;
  EXPECT_NE(one.find("depth error: offset "), std::string::npos) << one;
  const auto light = [](const std::string& text) {
    const auto at = text.find("light and");
    return at == std::string::npos ? std::string() : text.substr(at);
  };
  EXPECT_NE(light(one), light(two)) << "pick_n_stack draws its light from the seed";
}

TEST(SimSnapshotCommand, AnUnknownSceneFailsWithoutWritingAnything) {
  const fs::path out = fs::temp_directory_path() / "armlab_sim_snapshot_command_missing";
  fs::remove_all(out);
  EXPECT_NE(run("sim snapshot --scene no_such_scene --out " + out.string() + " --config " +
                armlab::testing::source_path("config")),
            0);
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace armlab::sim
