armlab_test(NAME control_test
  SOURCES triple_buffer_test.cpp loop_statistics_test.cpp safety_test.cpp control_loop_test.cpp
  DEPS armlab::control
  LABELS realtime)
armlab_test(NAME controller_test
  SOURCES controller_test.cpp
  DEPS armlab::cell_arm armlab::control armlab::servo_emulator
  TIMEOUT 600)
armlab_test(NAME controller_allocation_test
  SOURCES tick_allocation_test.cpp
  DEPS armlab::cell_arm armlab::control armlab::servo_emulator)
