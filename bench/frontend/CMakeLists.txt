supervins_benchmark(bench_frontend SOURCES bench_frontend.cpp DEPS supervins::frontend supervins::camera supervins::io)
# Real EuRoC images from ../shared when present (read at run time, never copied).
target_compile_definitions(bench_frontend PRIVATE SUPERVINS_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
