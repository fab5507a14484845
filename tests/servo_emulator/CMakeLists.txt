armlab_test(NAME servo_emulator_test
  SOURCES servo_profile_test.cpp x430_servo_test.cpp servo_bus_test.cpp faults_test.cpp arm_servos_test.cpp
  DEPS armlab::servo_emulator)
armlab_test(NAME servo_emulator_pty_test
  SOURCES pty_test.cpp independent_client_test.cpp
  DEPS armlab::servo_emulator
  LABELS realtime)
armlab_test(NAME servo_emulator_soak_test
  SOURCES soak_test.cpp
  DEPS armlab::servo_emulator
  TIMEOUT 180)
armlab_test(NAME sim_servos_command_test
  SOURCES sim_servos_command_test.cpp
  DEPS armlab::dynamixel)
target_compile_definitions(sim_servos_command_test PRIVATE ARMLABD_PATH="$<TARGET_FILE:armlabd>")
add_dependencies(sim_servos_command_test armlabd)
armlab_test(NAME servo_emulator_arm_test
  SOURCES arm_on_emulator_test.cpp
  DEPS armlab::servo_emulator armlab::arm)
