find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)
pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)

# The simulated camera: render scene, rasterizer, sensor model, AprilTag textures, the world's camera.
armlab_module(NAME sim_camera
  SOURCES camera_renderer.cpp rasterizer.cpp meshes.cpp sensor_model.cpp shadow_map.cpp lens.cpp apriltag_texture.cpp
          board_scene.cpp sim_camera_source.cpp world_camera.cpp
  DEPS armlab::world armlab::camera armlab::kinematics PkgConfig::APRILTAG opencv_imgproc)
