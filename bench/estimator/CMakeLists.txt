supervins_benchmark(bench_estimator SOURCES bench_estimator.cpp DEPS supervins::estimator supervins::imu)
target_include_directories(bench_estimator PRIVATE ${PROJECT_SOURCE_DIR}/tests)
