supervins_module(nn
  SOURCES tensor.cpp safetensors.cpp conv_graph.cpp dense_ops.cpp weight_loading.cpp superpoint.cpp
    matmul.cpp sequence_ops.cpp lightglue.cpp xfeat.cpp
  DEPS supervins::common supervins::io dnnl::dnnl opencv_core opencv_imgproc nlohmann_json::nlohmann_json Eigen3::Eigen)
