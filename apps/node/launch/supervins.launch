<!-- supervins_node with a VINS-Fusion / SuperVINS config (docs/ros.md):
       roslaunch supervins supervins.launch config:=$PWD/config/euroc_stereo_imu.yaml
     then play a bag (rosbag play MH_01_easy.bag) or start the camera and IMU drivers.
     rviz:=true opens RViz with rviz/supervins.rviz. -->
<launch>
  <arg name="config" doc="VINS-Fusion / SuperVINS config file (absolute path)"/>
  <arg name="frontend" default="klt" doc="klt, superpoint, hybrid or xfeat"/>
  <arg name="loop_closure" default="false"/>
  <arg name="frame_queue" default="2" doc="frames waiting at most; more are dropped (counted)"/>
  <arg name="output_tum" default="" doc="write the VIO trajectory here (TUM) at shutdown"/>
  <arg name="output_loop_tum" default="" doc="... and the loop-corrected one"/>
  <arg name="stats" default="" doc="write the input counts as JSON here at shutdown"/>
  <arg name="calibration" default="" doc="EuRoC folder or converted bag whose calibration fills what the config leaves out"/>
  <arg name="rviz" default="false"/>

  <node pkg="supervins" type="supervins_node" name="supervins" output="screen" required="true">
    <param name="config" value="$(arg config)"/>
    <param name="frontend" value="$(arg frontend)"/>
    <param name="loop_closure" value="$(arg loop_closure)"/>
    <param name="frame_queue" value="$(arg frame_queue)"/>
    <param name="output_tum" value="$(arg output_tum)"/>
    <param name="output_loop_tum" value="$(arg output_loop_tum)"/>
    <param name="stats" value="$(arg stats)"/>
    <param name="calibration" value="$(arg calibration)"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find supervins)/rviz/supervins.rviz"/>
</launch>
