<?xml version="1.0"?>
<package format="3">
  <name>gohome</name>
  <version>0.1.0</version>
  <description>GOHOME motion forecasting: graph-oriented heatmap output, C++ inference core,
    ROS 1 predictor nodelet with an LCM mirror, and PyTorch training.</description>
  <maintainer email="gohome@example.org">gohome developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_geometry_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>diagnostic_msgs</depend>
  <depend>eigen</depend>
  <depend>nlohmann-json-dev</depend>
  <depend>lcm</depend>
  <build_depend>libopencv-dev</build_depend>
  <build_depend>message_generation</build_depend>
  <build_export_depend>message_runtime</build_export_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rosbash</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- only for demo.launch rviz:=true -->
  <exec_depend>rviz</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
