supervins_test(test_nn
  SOURCES nn_test_support.cpp test_superpoint_parity.cpp test_lightglue_parity.cpp
  DEPS supervins::nn opencv_imgcodecs)
