find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
armlab_module(NAME camera
  SOURCES frame.cpp frame_pool.cpp camera_config.cpp board.cpp snapshot.cpp replay_source.cpp
          opencv_setup.cpp
  DEPS armlab::core opencv_core opencv_imgproc opencv_imgcodecs
  PRIVATE_DEPS nlohmann_json::nlohmann_json)

# The RealSense source, when librealsense2 is installed (Intel's packages, or built from source
# into /opt/librealsense as the README says). Optional: without it nothing else changes, and
# `camera: realsense` is refused with how to install it.
find_package(realsense2 CONFIG QUIET HINTS /opt/librealsense)
if(realsense2_FOUND)
  message(STATUS "RealSense source: on (librealsense2 ${realsense2_VERSION} in ${realsense2_DIR})")
  armlab_module(NAME realsense
    SOURCES realsense_source.cpp
    DEPS armlab::camera realsense2::realsense2 opencv_imgproc)
else()
  message(STATUS "RealSense source: off (librealsense2 not found)")
endif()
