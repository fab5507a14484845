armlab_bench(NAME cell_sim_cell_bench SOURCES sim_cell_bench.cpp DEPS armlab::cell_sim)
