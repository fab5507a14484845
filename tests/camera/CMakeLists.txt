armlab_test(NAME camera_test
  SOURCES frame_test.cpp frame_pool_test.cpp camera_config_test.cpp board_test.cpp
          snapshot_test.cpp replay_source_test.cpp frame_mailbox_test.cpp
  DEPS armlab::camera)
