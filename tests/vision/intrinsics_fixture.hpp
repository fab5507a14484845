#pragma once
// Checkerboard pictures from the simulated camera for the intrinsics calibration's tests: a
// printed board (a plane with a checkerboard texture and a white margin) seen from a dozen poses
// 0.45 to 0.7 m away, tilted up to 35 degrees, the board reaching towards the image's corners.

#include <unistd.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "armlab/camera/camera_config.hpp"
#include "armlab/sim_camera/camera_renderer.hpp"
#include "armlab/vision/intrinsics_calibration.hpp"

namespace armlab::vision::testing {

// The board's plane (z = 0, centred on the world origin) with its squares as a texture.
inline sim::RenderScene checkerboard_scene(const CheckerboardOptions& o) {
  const int squares_x = o.inner_corners_x + 1, squares_y = o.inner_corners_y + 1;
  sim::RenderTexture texture;
  texture.width_texels = squares_x + 2;  // one white square of margin each side
  texture.height_texels = squares_y + 2;
  for (int row = 0; row < texture.height_texels; ++row) {
    for (int col = 0; col < texture.width_texels; ++col) {
      const bool margin = row == 0 || col == 0 || row == texture.height_texels - 1 ||
                          col == texture.width_texels - 1;
      texture.texels.push_back(margin || (row + col) % 2 == 0 ? 255 : 0);
    }
  }
  sim::RenderScene scene;
  scene.textures.push_back(texture);
  sim::RenderPrimitive plane;
  plane.shape = sim::RenderShape::kPlane;
  plane.half_size_m =
      Vec3(0.5 * texture.width_texels * o.square_m, 0.5 * texture.height_texels * o.square_m, 0.0);
  plane.albedo = {0.85f, 0.85f, 0.85f};
  plane.texture_id = 0;
  scene.primitives.push_back(plane);
  scene.lights.push_back(sim::RenderLight{Vec3(0.2, 0.1, -1.0).normalized(), 0.7, 5000.0});
  return scene;
}

// A camera at `eye` looking at `target`, turned `roll_rad` about its optical axis.
inline Transform look_at(const Vec3& eye, const Vec3& target, double roll_rad) {
  const Vec3 z = (target - eye).normalized();
  Vec3 x = z.cross(Vec3::UnitY());
  if (x.norm() < 1e-6) x = Vec3::UnitX();
  x.normalize();
  const Vec3 y = z.cross(x);
  Mat3 R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  return make_transform(R * Eigen::AngleAxisd(roll_rad, Vec3::UnitZ()).toRotationMatrix(), eye);
}

// Twelve views: tilts of 0 to 35 degrees from above in different directions, the board's centre
// off the optical axis by up to a third of the field so its corners reach the image's edges.
inline std::vector<Transform> checkerboard_poses() {
  std::vector<Transform> poses;
  for (int i = 0; i < 12; ++i) {
    const double tilt = (i % 4) * 0.2;  // 0 .. 0.6 rad
    const double direction = 0.9 * i;
    const double distance = 0.45 + 0.025 * (i % 5);
    const Vec3 eye = distance * Vec3(std::sin(tilt) * std::cos(direction),
                                     std::sin(tilt) * std::sin(direction), std::cos(tilt));
    const Vec3 target(0.05 * std::cos(2.1 * i), 0.04 * std::sin(1.7 * i), 0.0);
    poses.push_back(look_at(eye, target, 0.3 * std::sin(1.3 * i)));
  }
  return poses;
}

inline std::vector<cv::Mat> render_checkerboards(const camera::CameraConfig& camera,
                                                 const CheckerboardOptions& o) {
  sim::CameraRenderer renderer(camera, sim::RenderOptions{7});
  const sim::RenderScene scene = checkerboard_scene(o);
  std::vector<cv::Mat> images;
  for (const Transform& T : checkerboard_poses()) {
    camera::Frame frame;
    renderer.render(scene, T, TimePoint{0}, frame);
    images.push_back(frame.color_bgr.clone());
  }
  return images;
}

// A fresh folder under the system's temporary folder, removed by the destructor.
struct TempFolder {
  std::filesystem::path path;
  explicit TempFolder(const std::string& name)
      : path(std::filesystem::temp_directory_path() /
             ("armlab_" + name + "_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~TempFolder() { std::filesystem::remove_all(path); }
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;

  void write(const std::vector<cv::Mat>& images, const std::string& prefix = "view") const {
    for (std::size_t i = 0; i < images.size(); ++i) {
      char name[64];
      std::snprintf(name, sizeof name, "%s_%02zu.png", prefix.c_str(), i);
      cv::imwrite((path / name).string(), images[i]);
    }
  }
};

}  // namespace armlab::vision::testing
