cmake_minimum_required(VERSION 3.22)
project(supervins VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SUPERVINS_WERROR "Treat compiler warnings as errors" ON)
option(SUPERVINS_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SUPERVINS_BUILD_BENCH "Build the Google Benchmark micro-benchmarks" ON)
option(SUPERVINS_SANITIZE "Build everything with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(SUPERVINS_FUZZ "Build the libFuzzer targets of fuzz/ with ASan + UBSan (clang only; make fuzz)" OFF)
if(SUPERVINS_SANITIZE OR SUPERVINS_FUZZ)
  # Any undefined behaviour stops the program, so that a test or the fuzzer cannot miss it.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SUPERVINS_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SUPERVINS_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Third-party libraries, all from Debian packages (scripts/install_deps.sh).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs video calib3d features2d)
# Debian's oneDNN package config demands OpenCL headers for a GPU runtime we never use, so the
# CPU library is imported directly.
find_library(DNNL_LIBRARY NAMES dnnl REQUIRED)
find_path(DNNL_INCLUDE_DIR oneapi/dnnl/dnnl.hpp REQUIRED)
add_library(dnnl::dnnl UNKNOWN IMPORTED)
set_target_properties(dnnl::dnnl PROPERTIES IMPORTED_LOCATION ${DNNL_LIBRARY}
  INTERFACE_INCLUDE_DIRECTORIES ${DNNL_INCLUDE_DIR})
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)
# SHA-256 of weight files for the run report (libssl-dev).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
include(cmake/Ros1.cmake)  # optional: SUPERVINS_WITH_ROS

# Project-wide warning flags, applied through an interface target so that third-party
# headers (included as SYSTEM) do not trip them.
add_library(supervins_warnings INTERFACE)
target_compile_options(supervins_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
  -Wnon-virtual-dtor -Wcast-align -Woverloaded-virtual -Wnull-dereference)
if(SUPERVINS_WERROR)
  target_compile_options(supervins_warnings INTERFACE -Werror)
endif()

# Release builds tune for the machine they run on: the per-frame kernels (Eigen, our own
# loops) gain ~1.5x from AVX2/FMA, and the binaries are built where they run. AVX-512 code
# generation stays off: Eigen 3.4's AVX-512 paths make GCC 12 report out-of-bounds loads and
# uninitialised reads inside its intrinsic headers, and oneDNN picks AVX-512/bf16 kernels at run
# time by itself, whatever we compile with.
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-O3 -march=native -mno-avx512f)
endif()

# Helper: one static library per module under src/supervins/<module>.
function(supervins_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS" ${ARGN})
  add_library(supervins_${name} STATIC ${M_SOURCES})
  add_library(supervins::${name} ALIAS supervins_${name})
  target_include_directories(supervins_${name} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(supervins_${name} PUBLIC ${M_DEPS} PRIVATE supervins_warnings)
  set_property(GLOBAL APPEND PROPERTY SUPERVINS_MODULE_TARGETS supervins_${name})
endfunction()

add_subdirectory(src/supervins)
add_subdirectory(apps)

if(SUPERVINS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SUPERVINS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(SUPERVINS_FUZZ)
  add_subdirectory(fuzz)
endif()
