# The control socket (request parser, server, the request handler that drives a cell) is a
# library so its tests and the fuzzer drive it directly; the armlabd executable adds the subcommands.
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
armlab_module(NAME daemon
  SOURCES request.cpp control_server.cpp request_handler.cpp task_service.cpp task_files.cpp run_record.cpp web_bridge.cpp camera_view.cpp
  DEPS armlab::cell armlab::cell_sim armlab::cell_tasks armlab::web armlab::planner armlab::world armlab::control armlab::arm armlab::camera armlab::kinematics
       armlab::vision opencv_imgcodecs spdlog::spdlog nlohmann_json::nlohmann_json)

add_executable(armlabd main.cpp config_commands.cpp kinematics_commands.cpp servo_commands.cpp scene_commands.cpp
  sim_commands.cpp sim_run_command.cpp run_command.cpp snapshot_commands.cpp waypoint_commands.cpp)
target_link_libraries(armlabd PRIVATE armlab::daemon armlab::cell_config armlab::kinematics armlab::dynamixel armlab::servo_emulator armlab::world armlab::sim_camera armlab::camera armlab::arm armlab::control CLI11::CLI11 nlohmann_json::nlohmann_json PkgConfig::SYSTEMD)
target_compile_definitions(armlabd PRIVATE ARMLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
armlab_target_defaults(armlabd)
# `armlabd eval` (the vision module's evaluations), `armlabd detect` and `armlabd calibrate`.
target_sources(armlabd PRIVATE eval_commands.cpp eval_task_command.cpp vision_commands.cpp
  calibrate_commands.cpp)
target_link_libraries(armlabd PRIVATE armlab::vision)
# `armlabd check-task` (the planner's task files).
target_sources(armlabd PRIVATE task_commands.cpp camera_commands.cpp)
if(TARGET armlab::realsense)
  target_link_libraries(armlabd PRIVATE armlab::realsense)
  target_compile_definitions(armlabd PRIVATE ARMLAB_HAVE_REALSENSE=1)
endif()
target_link_libraries(armlabd PRIVATE armlab::planner)
install(TARGETS armlabd RUNTIME DESTINATION bin)
