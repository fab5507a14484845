armlab_test(NAME arm_test SOURCES conversions_test.cpp serial_arm_test.cpp emulated_arm_test.cpp
  DEPS armlab::arm armlab::servo_emulator util)
