supervins_test(test_nn
  SOURCES nn_test_support.cpp test_superpoint_parity.cpp test_lightglue_parity.cpp test_onnx_parity.cpp
    test_weight_errors.cpp test_features_command.cpp test_compute_threads.cpp
    test_subpixel_keypoints.cpp
  DEPS supervins::nn opencv_imgcodecs opencv_imgproc)
find_package(OpenMP REQUIRED COMPONENTS CXX)
target_link_libraries(test_nn PRIVATE OpenMP::OpenMP_CXX)  # omp_get_max_threads in test_compute_threads

# ONNX Runtime (npm onnxruntime-node) is the oracle of the third-party-weight parity tests only.
# It is installed into the build folder when npm is available; without it those tests skip with
# a message saying so.
set(NN_ORACLE_DIR ${CMAKE_CURRENT_BINARY_DIR}/oracle)
configure_file(oracle/package.json ${NN_ORACLE_DIR}/package.json COPYONLY)
configure_file(oracle/run_onnx.js ${NN_ORACLE_DIR}/run_onnx.js COPYONLY)
find_program(NPM_EXECUTABLE npm)
if(NPM_EXECUTABLE AND NOT EXISTS ${NN_ORACLE_DIR}/node_modules/onnxruntime-node/package.json)
  message(STATUS "nn tests: installing the onnxruntime-node test oracle with npm")
  execute_process(COMMAND ${NPM_EXECUTABLE} install --ignore-scripts --no-audit --no-fund
                  WORKING_DIRECTORY ${NN_ORACLE_DIR} TIMEOUT 600 RESULT_VARIABLE npm_result OUTPUT_QUIET ERROR_QUIET)
  if(NOT npm_result EQUAL 0)
    message(STATUS "nn tests: npm install failed (${npm_result}); the ONNX Runtime parity tests will skip")
  endif()
endif()
target_compile_definitions(test_nn PRIVATE SUPERVINS_NN_ORACLE_DIR="${NN_ORACLE_DIR}")
add_dependencies(test_nn supervins)  # test_features_command runs the command
