# The cell module, as four libraries so each user links only what it needs:
#   cell_arm  the one ControlStack, and the arm in lockstep (emulated servos in memory) and in
#             realtime (a serial port): what the controller's tests and benchmarks run;
#   cell      the Cell interface's drivers (brake, wait, snapshots, the camera thread) and the
#             hardware body: what the daemon runs on the real arm; no MuJoCo, no apriltag;
#   cell_tasks  tasks on any cell from what its camera sees (CellVision, the stacking): vision and
#             the planner, no simulator (it cannot reach a simulated cell's truth);
#   cell_sim  the simulated bodies (MuJoCo world, rendered camera) and the simulated run;
#   cell_config  the daemon config file, armlabd.yaml.
armlab_module(NAME cell_arm
  SOURCES control_stack.cpp lockstep_arm.cpp realtime_arm.cpp
  DEPS armlab::control armlab::arm armlab::servo_emulator spdlog::spdlog)

armlab_module(NAME cell
  SOURCES hardware_cell.cpp motion.cpp snapshots.cpp camera_thread.cpp
  DEPS armlab::cell_arm armlab::camera armlab::kinematics)

armlab_module(NAME cell_tasks
  SOURCES cell_vision.cpp stacking.cpp task_run.cpp cell_task.cpp
  DEPS armlab::cell armlab::vision armlab::planner)

armlab_module(NAME cell_sim
  SOURCES sim_cell.cpp sim_run.cpp vision_eval.cpp
  DEPS armlab::cell armlab::cell_tasks armlab::world armlab::sim_camera armlab::vision armlab::planner)

# The daemon config file (armlabd.yaml): its own target, so check-config and the tests read it
# without linking a cell.
armlab_module(NAME cell_config
  SOURCES cell_config.cpp
  DEPS armlab::core armlab::control)
