find_package(GTest REQUIRED)
include(GoogleTest)

# Tests that use the third-party files in ../shared find them here at run time (never copied
# into the repository); SUPERVINS_SHARED in the environment overrides it. They skip with a
# message when the folder is absent.
set(SUPERVINS_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "Folder with third-party test data")

add_library(supervins_test_support STATIC support/test_support.cpp support/headless_browser.cpp)
target_include_directories(supervins_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(supervins_test_support PUBLIC GTest::gtest supervins::common nlohmann_json::nlohmann_json
  PRIVATE supervins_warnings)
target_compile_definitions(supervins_test_support PRIVATE
  SUPERVINS_SHARED_DIR="${SUPERVINS_SHARED_DIR}"
  SUPERVINS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SUPERVINS_BINARY_DIR="${PROJECT_BINARY_DIR}")

# supervins_test(<name> SOURCES ... DEPS ...): one GoogleTest executable, each TEST a ctest.
function(supervins_test name)
  cmake_parse_arguments(T "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE supervins_test_support GTest::gtest_main ${T_DEPS} supervins_warnings)
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS "${T_LABELS}")
endfunction()

file(GLOB SUPERVINS_TEST_MODULES LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${SUPERVINS_TEST_MODULES})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
