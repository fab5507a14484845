armlab_test(NAME daemon_check_config_test SOURCES check_config_test.cpp)
target_compile_definitions(daemon_check_config_test PRIVATE ARMLABD_PATH="$<TARGET_FILE:armlabd>")
add_dependencies(daemon_check_config_test armlabd)

# `armlabd check-task` and check-config on the shipped tasks (issue 12).
armlab_test(NAME daemon_check_task_test SOURCES check_task_test.cpp)
target_compile_definitions(daemon_check_task_test PRIVATE ARMLABD_PATH="$<TARGET_FILE:armlabd>")
add_dependencies(daemon_check_task_test armlabd)

armlab_test(NAME daemon_sim_run_test
  SOURCES sim_run_command_test.cpp
  DEPS armlab::camera nlohmann_json::nlohmann_json
  LABELS realtime
  SERIAL)
target_compile_definitions(daemon_sim_run_test PRIVATE ARMLABD_PATH="$<TARGET_FILE:armlabd>")
add_dependencies(daemon_sim_run_test armlabd)

# The daemon and armlabctl end to end (realtime: alone).
armlab_test(NAME daemon_run_test
  SOURCES run_test.cpp
  LABELS realtime
  SERIAL)
target_compile_definitions(daemon_run_test PRIVATE ARMLABD_PATH="$<TARGET_FILE:armlabd>" ARMLABCTL_PATH="$<TARGET_FILE:armlabctl>")
add_dependencies(daemon_run_test armlabd armlabctl)

# Config errors, ports and command-line values as people give them (helper "inputs").
armlab_test(NAME daemon_inputs_test SOURCES inputs_test.cpp TIMEOUT 900)
target_compile_definitions(daemon_inputs_test PRIVATE ARMLABD_PATH="$<TARGET_FILE:armlabd>")
add_dependencies(daemon_inputs_test armlabd)

# The daemon against a hostile user (issue 9), end to end (realtime: alone).
armlab_test(NAME daemon_run_hardening_test
  SOURCES run_hardening_test.cpp
  DEPS nlohmann_json::nlohmann_json
  TIMEOUT 600
  LABELS realtime
  SERIAL)
target_compile_definitions(daemon_run_hardening_test PRIVATE ARMLABD_PATH="$<TARGET_FILE:armlabd>" ARMLABCTL_PATH="$<TARGET_FILE:armlabctl>")
add_dependencies(daemon_run_hardening_test armlabd armlabctl)

# The request parser and the control server alone (no cell).
armlab_test(NAME daemon_control_server_test
  SOURCES request_test.cpp control_server_test.cpp
  DEPS armlab::daemon)

# armlabd run --config with cell: hardware on `armlabd sim servos`'s pty and a replay camera, and
# with cell: sim (issue 10), end to end (realtime: alone).
armlab_test(NAME daemon_run_hardware_test
  SOURCES run_hardware_test.cpp
  TIMEOUT 600
  LABELS realtime
  SERIAL)
if(TARGET armlab::realsense)
  target_compile_definitions(daemon_run_hardware_test PRIVATE ARMLAB_HAVE_REALSENSE=1)
endif()
target_compile_definitions(daemon_run_hardware_test PRIVATE ARMLABD_PATH="$<TARGET_FILE:armlabd>" ARMLABCTL_PATH="$<TARGET_FILE:armlabctl>")
add_dependencies(daemon_run_hardware_test armlabd armlabctl)

# `armlabd eval task`: lockstep runs of the scene's event, counted and timed.
armlab_test(NAME daemon_eval_task_test
  SOURCES eval_task_command_test.cpp
  DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(daemon_eval_task_test PRIVATE ARMLABD_PATH="$<TARGET_FILE:armlabd>")
add_dependencies(daemon_eval_task_test armlabd)

# Tasks through the control socket, and who may connect (issue 15), end to end (realtime: alone).
armlab_test(NAME daemon_run_task_test
  SOURCES run_task_test.cpp
  DEPS nlohmann_json::nlohmann_json
  TIMEOUT 600
  LABELS realtime
  SERIAL)
target_compile_definitions(daemon_run_task_test PRIVATE ARMLABD_PATH="$<TARGET_FILE:armlabd>" ARMLABCTL_PATH="$<TARGET_FILE:armlabctl>")
add_dependencies(daemon_run_task_test armlabd armlabctl)

# cmake --install into a DESTDIR: the files, the unit (systemd-analyze verify), the udev rule.
armlab_test(NAME daemon_install_test SOURCES install_test.cpp)
target_compile_definitions(daemon_install_test PRIVATE ARMLAB_BUILD_DIR="${PROJECT_BINARY_DIR}")
add_dependencies(daemon_install_test armlabd armlabctl)

# Teach and repeat through the socket on the simulated cell (issue 15; realtime: alone).
armlab_test(NAME daemon_run_teach_test
  SOURCES run_teach_test.cpp
  DEPS nlohmann_json::nlohmann_json armlab::planner armlab::kinematics
  TIMEOUT 900
  LABELS realtime
  SERIAL)
target_compile_definitions(daemon_run_teach_test PRIVATE ARMLABD_PATH="$<TARGET_FILE:armlabd>" ARMLABCTL_PATH="$<TARGET_FILE:armlabctl>")
add_dependencies(daemon_run_teach_test armlabd armlabctl)

# The web endpoint of the running daemon (issue 13): /metrics, the state, moves and the e-stop.
armlab_test(NAME daemon_run_web_test
  SOURCES run_web_test.cpp
  DEPS nlohmann_json::nlohmann_json
  TIMEOUT 300
  LABELS realtime
  SERIAL)
target_compile_definitions(daemon_run_web_test PRIVATE ARMLABD_PATH="$<TARGET_FILE:armlabd>" ARMLABCTL_PATH="$<TARGET_FILE:armlabctl>")
add_dependencies(daemon_run_web_test armlabd armlabctl)

# The page in headless Chromium against the running daemon (realtime: alone).
armlab_test(NAME daemon_run_page_test
  SOURCES run_page_test.cpp
  DEPS armlab_test_browser nlohmann_json::nlohmann_json
  TIMEOUT 600
  LABELS realtime
  SERIAL)
target_compile_definitions(daemon_run_page_test PRIVATE ARMLABD_PATH="$<TARGET_FILE:armlabd>"
  ARMLABCTL_PATH="$<TARGET_FILE:armlabctl>" ARMLAB_ARTIFACTS_DIR="${CMAKE_BINARY_DIR}/artifacts")
add_dependencies(daemon_run_page_test armlabd armlabctl armlab_page)
