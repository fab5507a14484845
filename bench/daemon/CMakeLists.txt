armlab_bench(NAME daemon_sim_cell_bench SOURCES sim_cell_bench.cpp DEPS armlab::daemon)
