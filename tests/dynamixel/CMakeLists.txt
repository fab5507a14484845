armlab_test(NAME dynamixel_test
  SOURCES vectors_test.cpp parser_test.cpp control_table_test.cpp transport_test.cpp
          bus_test.cpp late_reply_test.cpp no_alloc_test.cpp
  DEPS armlab::dynamixel util Threads::Threads)
# Needs the servo emulator (module servo_emulator), so it is its own executable.
armlab_test(NAME dynamixel_scan_test SOURCES scan_test.cpp DEPS armlab::dynamixel armlab::servo_emulator)
# Late replies from the emulator on a pty (module servo_emulator).
armlab_test(NAME dynamixel_late_reply_test SOURCES late_reply_emulator_test.cpp
  DEPS armlab::dynamixel armlab::servo_emulator LABELS realtime)
