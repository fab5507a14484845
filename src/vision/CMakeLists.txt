find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc calib3d)
pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)

# AprilTag calibration of the camera and pixel-to-world (later: block detection, the world model).
armlab_module(NAME vision
  SOURCES tag_detector.cpp calibration.cpp calibration_check.cpp
  DEPS armlab::camera armlab::core opencv_core opencv_imgproc
  PRIVATE_DEPS opencv_calib3d PkgConfig::APRILTAG)
