<?xml version="1.0"?>
<!-- Lets roslaunch and rostest find supervins_node in the build tree (apps/node/CMakeLists.txt). -->
<package format="2">
  <name>supervins</name>
  <version>0.1.0</version>
  <description>SuperVINS in C++: visual-inertial odometry and SLAM as a ROS 1 node (supervins_node).</description>
  <maintainer email="nobody@localhost">The SuperVINS-C++ authors</maintainer>
  <license>BSD</license>
  <depend>roscpp</depend>
  <depend>sensor_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>tf2_ros</depend>
</package>
