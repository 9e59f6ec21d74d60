# The commit this build comes from, for the run report (build_info.h): `git describe --always
# --dirty` of the source, taken at every build by cmake/write_build_info.cmake, which rewrites
# build_info.cpp only when the value changed (one small file recompiled after a commit, a checkout
# or a change of the dirty state).
set(SUPERVINS_BUILD_INFO_CPP ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp)
add_custom_target(supervins_build_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DIN=${CMAKE_CURRENT_SOURCE_DIR}/build_info.cpp.in
          -DOUT=${SUPERVINS_BUILD_INFO_CPP} -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE}
          -DCMAKE_CXX_COMPILER_ID=${CMAKE_CXX_COMPILER_ID} -DCMAKE_CXX_COMPILER_VERSION=${CMAKE_CXX_COMPILER_VERSION}
          -P ${PROJECT_SOURCE_DIR}/cmake/write_build_info.cmake
  BYPRODUCTS ${SUPERVINS_BUILD_INFO_CPP}
  COMMENT "git describe for build_info.cpp"
  VERBATIM)

supervins_module(common
  SOURCES time.cpp option_table.cpp text_file.cpp error.cpp yaml_file.cpp bounds.cpp retain_freed_memory.cpp machine_info.cpp
          ${SUPERVINS_BUILD_INFO_CPP}
  DEPS Eigen3::Eigen spdlog::spdlog fmt::fmt yaml-cpp)
add_dependencies(supervins_common supervins_build_info)
