armlab_bench(NAME vision_bench SOURCES vision_bench.cpp DEPS armlab::vision armlab::sim_camera)
armlab_bench(NAME vision_blocks_bench SOURCES block_bench.cpp DEPS armlab::vision armlab::cell_sim)
