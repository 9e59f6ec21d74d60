supervins_benchmark(bench_nn SOURCES bench_nn.cpp DEPS supervins::nn opencv_imgcodecs opencv_imgproc fmt::fmt)
target_compile_definitions(bench_nn PRIVATE SUPERVINS_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
  SUPERVINS_MODELS_DIR="${PROJECT_SOURCE_DIR}/models" SUPERVINS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SUPERVINS_SIM_SUITE_DIR="${PROJECT_SOURCE_DIR}/../sim-suite")
