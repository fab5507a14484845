armlab_test(NAME sim_test
  SOURCES servo_profile_test.cpp x430_servo_test.cpp servo_bus_test.cpp faults_test.cpp arm_servos_test.cpp
  DEPS armlab::sim)
armlab_test(NAME sim_world_test
  SOURCES scene_test.cpp scoring_test.cpp physics_test.cpp arm_test.cpp emulated_arm_test.cpp
  DEPS armlab::sim armlab::kinematics)
armlab_test(NAME sim_pty_test
  SOURCES pty_test.cpp independent_client_test.cpp
  DEPS armlab::sim)
armlab_test(NAME sim_soak_test
  SOURCES soak_test.cpp
  DEPS armlab::sim
  TIMEOUT 180)
armlab_test(NAME sim_servos_command_test
  SOURCES sim_servos_command_test.cpp
  DEPS armlab::dynamixel)
target_compile_definitions(sim_servos_command_test PRIVATE ARMLABD_PATH="$<TARGET_FILE:armlabd>")
add_dependencies(sim_servos_command_test armlabd)
armlab_test(NAME sim_arm_test
  SOURCES arm_on_emulator_test.cpp
  DEPS armlab::sim armlab::arm)

# The simulated camera's tests.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
armlab_test(NAME sim_camera_test
  SOURCES tag_decoding_test.cpp camera_renderer_test.cpp apriltag_texture_test.cpp sim_camera_source_test.cpp
          world_camera_test.cpp
  DEPS armlab::sim armlab::kinematics opencv_imgproc opencv_imgcodecs apriltag-utils)
armlab_test(NAME sim_snapshot_command_test
  SOURCES sim_snapshot_command_test.cpp
  DEPS armlab::camera opencv_core)
target_compile_definitions(sim_snapshot_command_test PRIVATE ARMLABD_PATH="$<TARGET_FILE:armlabd>")
add_dependencies(sim_snapshot_command_test armlabd)
