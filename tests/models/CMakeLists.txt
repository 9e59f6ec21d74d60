supervins_test(test_models
  SOURCES test_shipped_weights.cpp
  DEPS supervins::nn opencv_imgcodecs nlohmann_json::nlohmann_json)
