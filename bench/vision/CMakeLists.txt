armlab_bench(NAME vision_bench SOURCES vision_bench.cpp DEPS armlab::vision armlab::sim_camera)
