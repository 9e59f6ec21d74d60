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

# supervins_node end to end: its own roscore at a free port, roslaunch, rosbag play at 1x and 5x,
# rosbag record (node_test.py; skipped, exit 77, without ros-core's tools).
add_test(NAME BagNode.PlaysABagIntoTheNodeAt1xAnd5x
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/node_test.py --supervins $<TARGET_FILE:supervins>
          --package-path ${PROJECT_BINARY_DIR}/ros --source-dir ${PROJECT_SOURCE_DIR}
          --scratch ${PROJECT_BINARY_DIR}/test_scratch/BagNode)
# RUN_SERIAL: a real-time test (1x must keep up); under ctest -j2 beside other tests on a
# 2-core machine the node fell to 12 % of the frames.
set_tests_properties(BagNode.PlaysABagIntoTheNodeAt1xAnd5x PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900 RUN_SERIAL TRUE)
add_dependencies(test_bag supervins_node)
