# libFuzzer targets for every parser (SUPERVINS_FUZZ=ON, clang only; `make fuzz` builds them in
# build-fuzz/ and runs bench/run_fuzz.py). Each target catches std::exception - the contract for
# bad input - so that what libFuzzer reports is a crash, a sanitizer finding, a leak, a timeout
# or an out-of-memory.
foreach(target fuzz_trajectory fuzz_euroc_dataset fuzz_yaml_configs fuzz_binary_files)
  add_executable(${target} ${target}.cpp)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endforeach()
target_link_libraries(fuzz_trajectory PRIVATE supervins::io)
target_link_libraries(fuzz_euroc_dataset PRIVATE supervins::io)
target_link_libraries(fuzz_yaml_configs PRIVATE supervins::config supervins::io)
target_link_libraries(fuzz_binary_files PRIVATE supervins::nn supervins::loop)
