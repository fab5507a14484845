find_package(mujoco REQUIRED)
# Debian's libmujoco-dev 2.2.2 exports include directories it does not install (qhull, ...); keep
# the ones that exist so the imported target is usable.
get_target_property(_mujoco_includes mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
set(_mujoco_existing)
foreach(_dir IN LISTS _mujoco_includes)
  if(EXISTS "${_dir}")
    list(APPEND _mujoco_existing "${_dir}")
  endif()
endforeach()
set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_mujoco_existing}")

# The MuJoCo cell: MJCF from the robot model and a scene, blocks, scoring. MuJoCo stays private;
# armlab::camera is for the board (scoring's zones come from its tags).
armlab_module(NAME world
  SOURCES blocks.cpp scene.cpp scoring.cpp arm_geometry.cpp mjcf_builder.cpp world.cpp
  DEPS armlab::servo_emulator armlab::kinematics armlab::camera nlohmann_json::nlohmann_json
  PRIVATE_DEPS mujoco::mujoco)
