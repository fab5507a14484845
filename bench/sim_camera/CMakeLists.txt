armlab_bench(NAME sim_render_bench SOURCES render_bench.cpp DEPS armlab::sim_camera)
