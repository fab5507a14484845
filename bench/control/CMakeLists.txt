armlab_bench(NAME control_bench SOURCES controller_bench.cpp DEPS armlab::cell_arm armlab::control armlab::servo_emulator)
