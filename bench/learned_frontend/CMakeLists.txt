supervins_benchmark(bench_learned_frontend SOURCES bench_learned_frontend.cpp
  DEPS supervins::frontend supervins::camera supervins::io supervins::config)
target_compile_definitions(bench_learned_frontend PRIVATE SUPERVINS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
