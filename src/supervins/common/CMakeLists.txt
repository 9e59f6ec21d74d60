# The commit this build comes from, for the run report (build_info.h). Taken at configure time;
# CMake configures again when HEAD moves (its reflog changes on every commit and checkout), so
# the value follows commits without a manual re-configure. Edits not yet committed show as
# "-dirty" only as of the last configure.
set(SUPERVINS_GIT_DESCRIBE "unknown")
find_package(Git QUIET)
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} RESULT_VARIABLE git_rc
                  OUTPUT_VARIABLE git_describe OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(git_rc EQUAL 0 AND git_describe)
    set(SUPERVINS_GIT_DESCRIBE "${git_describe}")
    execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --git-path logs/HEAD
                    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE git_reflog
                    OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    get_filename_component(git_reflog "${git_reflog}" ABSOLUTE BASE_DIR ${PROJECT_SOURCE_DIR})
    if(EXISTS "${git_reflog}")
      set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${git_reflog}")
    endif()
  endif()
endif()
string(TIMESTAMP SUPERVINS_CONFIGURED_UTC "%Y-%m-%dT%H:%M:%SZ" UTC)
configure_file(build_info.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp @ONLY)

supervins_module(common
  SOURCES time.cpp text_file.cpp error.cpp yaml_file.cpp retain_freed_memory.cpp machine_info.cpp
          ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp
  DEPS Eigen3::Eigen spdlog::spdlog fmt::fmt yaml-cpp)
