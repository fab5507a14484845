armlab_bench(NAME world_bench SOURCES world_bench.cpp DEPS armlab::world armlab::kinematics)
