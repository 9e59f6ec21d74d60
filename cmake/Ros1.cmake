# ROS 1 from Debian's packages (scripts/install_deps.sh): bags as a dataset source
# (`supervins run --bag`), `supervins convert`, and the `supervins_node` node. Optional: without
# the packages everything else builds and tests as before.
#
# Debian 12 ships ROS 1 with pkg-config files (roscpp, the message packages) but its
# rosbag_storage.pc asks for a "pluginlib" .pc that the (ROS 2) pluginlib package does not
# install, so rosbag_storage is found by hand. ROS 1's message headers use
# std::allocator<void>::rebind, which C++20 removed: targets that include them compile as C++17
# (supervins_ros1_cxx17 below) and talk to the rest through headers free of ROS.

find_package(PkgConfig QUIET)
set(_ros1_missing "")
if(PKG_CONFIG_FOUND)
  pkg_check_modules(SUPERVINS_ROS1_MSGS QUIET IMPORTED_TARGET
    roscpp_serialization rostime cpp_common std_msgs sensor_msgs geometry_msgs nav_msgs)
  pkg_check_modules(SUPERVINS_ROS1_NODE QUIET IMPORTED_TARGET roscpp tf2_ros)
  if(NOT SUPERVINS_ROS1_MSGS_FOUND)
    list(APPEND _ros1_missing "message packages (libsensor-msgs-dev, libnav-msgs-dev, ...)")
  endif()
  if(NOT SUPERVINS_ROS1_NODE_FOUND)
    list(APPEND _ros1_missing "roscpp/tf2_ros (libroscpp-dev, libtf2-ros-dev)")
  endif()
else()
  list(APPEND _ros1_missing "pkg-config")
endif()
find_path(SUPERVINS_ROSBAG_INCLUDE_DIR rosbag/bag.h)
find_library(SUPERVINS_ROSBAG_STORAGE_LIBRARY rosbag_storage)
find_library(SUPERVINS_ROSLZ4_LIBRARY roslz4)
find_library(SUPERVINS_CONSOLE_BRIDGE_LIBRARY console_bridge)
# pluginlib and class_loader (ROS 2 layout: include/<name>/<name>/...), needed by rosbag/bag.h.
find_path(SUPERVINS_PLUGINLIB_INCLUDE_DIR pluginlib/class_loader.hpp PATH_SUFFIXES pluginlib)
find_path(SUPERVINS_CLASS_LOADER_INCLUDE_DIR class_loader/class_loader.hpp PATH_SUFFIXES class_loader)
find_path(SUPERVINS_RCPPUTILS_INCLUDE_DIR rcpputils/shared_library.hpp PATH_SUFFIXES rcpputils)
find_path(SUPERVINS_RCUTILS_INCLUDE_DIR rcutils/types.h PATH_SUFFIXES rcutils)
find_path(SUPERVINS_AMENT_INDEX_INCLUDE_DIR ament_index_cpp/get_package_prefix.hpp PATH_SUFFIXES ament_index_cpp)
foreach(_v SUPERVINS_ROSBAG_INCLUDE_DIR SUPERVINS_ROSBAG_STORAGE_LIBRARY SUPERVINS_ROSLZ4_LIBRARY
    SUPERVINS_CONSOLE_BRIDGE_LIBRARY SUPERVINS_PLUGINLIB_INCLUDE_DIR SUPERVINS_CLASS_LOADER_INCLUDE_DIR
    SUPERVINS_RCPPUTILS_INCLUDE_DIR SUPERVINS_RCUTILS_INCLUDE_DIR SUPERVINS_AMENT_INDEX_INCLUDE_DIR)
  if(NOT ${_v})
    list(APPEND _ros1_missing "${_v} (librosbag-storage-dev)")
  endif()
endforeach()

if(_ros1_missing STREQUAL "")
  set(_ros1_found ON)
else()
  set(_ros1_found OFF)
endif()
option(SUPERVINS_WITH_ROS "Build the ROS 1 parts: run --bag, convert, supervins_node" ${_ros1_found})

if(SUPERVINS_WITH_ROS AND NOT _ros1_found)
  list(JOIN _ros1_missing ", " _ros1_missing_text)
  message(FATAL_ERROR "SUPERVINS_WITH_ROS is ON but ROS 1 is incomplete: missing ${_ros1_missing_text}. "
    "Run scripts/install_deps.sh, or configure with -DSUPERVINS_WITH_ROS=OFF.")
endif()

if(SUPERVINS_WITH_ROS)
  find_package(Boost REQUIRED COMPONENTS filesystem)
  add_library(supervins_rosbag_storage INTERFACE)
  target_include_directories(supervins_rosbag_storage SYSTEM INTERFACE ${SUPERVINS_ROSBAG_INCLUDE_DIR}
    ${SUPERVINS_PLUGINLIB_INCLUDE_DIR} ${SUPERVINS_CLASS_LOADER_INCLUDE_DIR} ${SUPERVINS_RCPPUTILS_INCLUDE_DIR}
    ${SUPERVINS_RCUTILS_INCLUDE_DIR} ${SUPERVINS_AMENT_INDEX_INCLUDE_DIR})
  target_link_libraries(supervins_rosbag_storage INTERFACE ${SUPERVINS_ROSBAG_STORAGE_LIBRARY}
    ${SUPERVINS_ROSLZ4_LIBRARY} ${SUPERVINS_CONSOLE_BRIDGE_LIBRARY} PkgConfig::SUPERVINS_ROS1_MSGS
    Boost::filesystem)
  add_library(supervins::rosbag_storage ALIAS supervins_rosbag_storage)
  add_library(supervins::roscpp ALIAS PkgConfig::SUPERVINS_ROS1_NODE)
  find_program(SUPERVINS_ROSCORE roscore)
  find_program(SUPERVINS_ROSBAG_TOOL rosbag)
  message(STATUS "SuperVINS: ROS 1 found (rosbag_storage ${SUPERVINS_ROSBAG_STORAGE_LIBRARY}, roscpp "
    "${SUPERVINS_ROS1_NODE_roscpp_VERSION}): run --bag, convert and supervins_node are built "
    "(-DSUPERVINS_WITH_ROS=OFF leaves them out)")
else()
  if(_ros1_found)
    message(STATUS "SuperVINS: ROS 1 found but SUPERVINS_WITH_ROS is OFF: run --bag, convert and supervins_node "
      "are left out")
  else()
    list(JOIN _ros1_missing ", " _ros1_missing_text)
    message(STATUS "SuperVINS: ROS 1 not found (missing ${_ros1_missing_text}): run --bag, convert and "
      "supervins_node are left out; scripts/install_deps.sh installs ROS 1 from Debian")
  endif()
endif()
