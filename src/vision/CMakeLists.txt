find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)

# AprilTag calibration of the camera, checkerboard calibration of its intrinsics, pixel-to-world,
# block detection and the world model.
armlab_module(NAME vision
  SOURCES tag_detector.cpp board_grid.cpp calibration.cpp calibration_check.cpp intrinsics_calibration.cpp
          colour_classifier.cpp arm_mask.cpp block_detector.cpp perception.cpp world_model.cpp
  DEPS armlab::camera armlab::core armlab::kinematics opencv_core opencv_imgproc
  PRIVATE_DEPS opencv_calib3d opencv_imgcodecs PkgConfig::APRILTAG)
