# ROS 1 bags (cmake/Ros1.cmake): the bag dataset source and the folder <-> bag conversion.
# C++17: ROS 1's message headers do not compile as C++20; the public headers here include no
# ROS header, so the rest of the project uses them from C++20.
if(NOT SUPERVINS_WITH_ROS)
  return()
endif()
supervins_module(bag
  SOURCES ros_messages.cpp bag_dataset.cpp bag_conversion.cpp
  DEPS supervins::io supervins::common supervins::rosbag_storage opencv_imgcodecs opencv_imgproc)
set_target_properties(supervins_bag PROPERTIES CXX_STANDARD 17)
