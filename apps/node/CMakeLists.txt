# supervins_node, the ROS 1 node (cmake/Ros1.cmake). C++17 for ROS 1's headers; the pipeline is
# reached through ROS-free headers (live_odometry.h).
add_executable(supervins_node supervins_node.cpp)
target_link_libraries(supervins_node PRIVATE supervins::pipeline supervins::bag supervins::roscpp supervins_warnings)
set_target_properties(supervins_node PROPERTIES CXX_STANDARD 17 RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# A ROS package in the build tree (build/ros/supervins: package.xml, the launch and RViz files and
# the node), so that `roslaunch supervins supervins.launch` finds it without catkin:
#   export ROS_PACKAGE_PATH=<build>/ros:$ROS_PACKAGE_PATH
set(SUPERVINS_ROS_PACKAGE_DIR ${PROJECT_BINARY_DIR}/ros/supervins)
configure_file(package.xml ${SUPERVINS_ROS_PACKAGE_DIR}/package.xml COPYONLY)
file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/launch ${SUPERVINS_ROS_PACKAGE_DIR}/launch SYMBOLIC)
file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/rviz ${SUPERVINS_ROS_PACKAGE_DIR}/rviz SYMBOLIC)
add_custom_command(TARGET supervins_node POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E create_symlink $<TARGET_FILE:supervins_node> ${SUPERVINS_ROS_PACKAGE_DIR}/supervins_node)
