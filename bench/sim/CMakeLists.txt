supervins_benchmark(bench_sim_render SOURCES bench_sim_render.cpp DEPS supervins::sim)
