# ROS 1 bags (issue 16): registered only when the bag module is built (cmake/Ros1.cmake).
# C++17: the fixtures write bags with ROS 1's message headers.
if(NOT SUPERVINS_WITH_ROS)
  message(STATUS "SuperVINS: tests/bag left out (SUPERVINS_WITH_ROS is OFF)")
  return()
endif()
supervins_test(test_bag
  SOURCES bag_fixture.cpp test_bag_dataset.cpp test_bag_command.cpp
  DEPS supervins::bag supervins::io supervins::rosbag_storage opencv_imgcodecs opencv_imgproc)
set_target_properties(test_bag PROPERTIES CXX_STANDARD 17)
# The command-line tests run the built `supervins`.
add_dependencies(test_bag supervins)
