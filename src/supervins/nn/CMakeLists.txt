supervins_module(nn
  SOURCES tensor.cpp safetensors.cpp conv_graph.cpp dense_ops.cpp weight_loading.cpp superpoint.cpp
    matmul.cpp row_softmax.cpp sequence_ops.cpp lightglue.cpp xfeat.cpp compute_threads.cpp
  DEPS supervins::common supervins::io dnnl::dnnl opencv_core opencv_imgproc nlohmann_json::nlohmann_json Eigen3::Eigen)
# omp_set_num_threads for ComputeThreads: oneDNN's own runtime (libgomp), linked privately so
# that -fopenmp does not spread to the modules that use nn.
find_package(OpenMP REQUIRED COMPONENTS CXX)
target_link_libraries(supervins_nn PRIVATE OpenMP::OpenMP_CXX)
