# The `supervins` command: one file per subcommand under commands/, registered in main.cpp.
file(GLOB SUPERVINS_COMMAND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/commands/*.cpp)
add_executable(supervins main.cpp ${SUPERVINS_COMMAND_SOURCES})
target_include_directories(supervins PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
get_property(SUPERVINS_MODULE_TARGETS GLOBAL PROPERTY SUPERVINS_MODULE_TARGETS)
target_link_libraries(supervins PRIVATE supervins_warnings CLI11::CLI11 ${SUPERVINS_MODULE_TARGETS})
set_target_properties(supervins PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
# `supervins features` reads the front end's settings from the shipped superpoint config by default.
target_compile_definitions(supervins PRIVATE SUPERVINS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
# ROS 1 (cmake/Ros1.cmake): --bag and `convert` are compiled in only with it; the node is its own target.
target_compile_definitions(supervins PRIVATE SUPERVINS_WITH_ROS=$<BOOL:${SUPERVINS_WITH_ROS}>)
if(SUPERVINS_WITH_ROS)
  add_subdirectory(node)
endif()
