armlab_bench(NAME servo_emulator_pty_bench SOURCES pty_cycle_bench.cpp DEPS armlab::servo_emulator)
