armlab_bench(NAME control_bench SOURCES controller_bench.cpp DEPS armlab::control armlab::servo_emulator)
