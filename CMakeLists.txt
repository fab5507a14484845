cmake_minimum_required(VERSION 3.25)
project(armlabd VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# The installed binaries keep the paths of libraries outside the system's (librealsense2 in
# /opt/librealsense).
set(CMAKE_INSTALL_RPATH_USE_LINK_PATH ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# ARMLAB_SANITIZE: OFF, ON or address (ASan + UBSan), thread (TSan; cannot be combined with ASan).
set(ARMLAB_SANITIZE OFF CACHE STRING "Sanitizers: OFF, ON/address (ASan+UBSan) or thread (TSan)")
set_property(CACHE ARMLAB_SANITIZE PROPERTY STRINGS OFF ON address thread)
option(ARMLAB_BUILD_TESTS "Build the GoogleTest suites" ON)
option(ARMLAB_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(ARMLAB_BUILD_FUZZ "Build libFuzzer targets (needs clang)" OFF)

include(cmake/armlab.cmake)

# Every dependency is a Debian package installed by scripts/setup.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)

# Modules in dependency order; each is added once it has content.
set(ARMLAB_MODULES core kinematics trajectory dynamixel servo_emulator arm control camera world sim_camera vision
                   planner cell web daemon cli)

foreach(module IN LISTS ARMLAB_MODULES)
  if(EXISTS ${CMAKE_SOURCE_DIR}/src/${module}/CMakeLists.txt)
    add_subdirectory(src/${module})
  endif()
endforeach()

include(cmake/install.cmake)

if(ARMLAB_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests/support)
  foreach(module IN LISTS ARMLAB_MODULES)
    if(EXISTS ${CMAKE_SOURCE_DIR}/tests/${module}/CMakeLists.txt)
      add_subdirectory(tests/${module})
    endif()
  endforeach()
endif()

if(ARMLAB_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  foreach(module IN LISTS ARMLAB_MODULES)
    if(EXISTS ${CMAKE_SOURCE_DIR}/bench/${module}/CMakeLists.txt)
      add_subdirectory(bench/${module})
    endif()
  endforeach()
endif()

if(ARMLAB_BUILD_FUZZ)
  foreach(module IN LISTS ARMLAB_MODULES)
    if(EXISTS ${CMAKE_SOURCE_DIR}/fuzz/${module}/CMakeLists.txt)
      add_subdirectory(fuzz/${module})
    endif()
  endforeach()
endif()
