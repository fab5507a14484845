armlab_test(NAME camera_test
  SOURCES frame_test.cpp frame_pool_test.cpp camera_config_test.cpp board_test.cpp
          snapshot_test.cpp replay_source_test.cpp frame_mailbox_test.cpp
  DEPS armlab::camera)

# The RealSense source through the real librealsense2 (a .bag of rendered frames), when it is
# installed; without it the build says "RealSense source: off" and this test is not built.
if(TARGET armlab::realsense)
  armlab_test(NAME realsense_source_test
    SOURCES realsense_source_test.cpp
    DEPS armlab::realsense)
  target_compile_definitions(realsense_source_test PRIVATE ARMLABD_PATH="$<TARGET_FILE:armlabd>")
  add_dependencies(realsense_source_test armlabd)
endif()
