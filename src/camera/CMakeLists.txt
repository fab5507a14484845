find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
armlab_module(NAME camera
  SOURCES frame.cpp frame_pool.cpp camera_config.cpp board.cpp snapshot.cpp replay_source.cpp
          opencv_setup.cpp
  DEPS armlab::core opencv_core opencv_imgproc opencv_imgcodecs
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
