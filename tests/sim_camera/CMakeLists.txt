find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
armlab_test(NAME sim_camera_test
  SOURCES tag_decoding_test.cpp camera_renderer_test.cpp apriltag_texture_test.cpp sim_camera_source_test.cpp
          world_camera_test.cpp
  DEPS armlab::sim_camera armlab::kinematics opencv_imgproc opencv_imgcodecs apriltag-utils)
armlab_test(NAME sim_snapshot_command_test
  SOURCES sim_snapshot_command_test.cpp
  DEPS armlab::camera opencv_core)
target_compile_definitions(sim_snapshot_command_test PRIVATE ARMLABD_PATH="$<TARGET_FILE:armlabd>")
add_dependencies(sim_snapshot_command_test armlabd)
