supervins_benchmark(bench_loop SOURCES bench_loop.cpp DEPS supervins::loop)
