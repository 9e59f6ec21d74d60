supervins_test(test_models
  SOURCES test_shipped_weights.cpp
  DEPS supervins::nn opencv_imgcodecs nlohmann_json::nlohmann_json)

# A measurement, not a test (ctest does not run it): ms per 752x480 frame of the shipped weights.
add_executable(time_shipped_weights time_shipped_weights.cpp)
target_link_libraries(time_shipped_weights PRIVATE supervins_test_support supervins::nn opencv_imgcodecs
  opencv_imgproc fmt::fmt supervins_warnings)
set_target_properties(time_shipped_weights PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
