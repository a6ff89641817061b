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
  <!-- Keys as rosdep's base.yaml / python.yaml name them for Debian 12 (docs/deploy.md). -->
  <depend>eigen</depend>
  <depend>nlohmann-json-dev</depend>
  <depend>liblcm-dev</depend>
  <!-- demo_evaluator links OpenCV at run time too -->
  <depend>libopencv-dev</depend>
  <build_depend>message_generation</build_depend>
  <build_depend>pybind11-dev</build_depend>
  <build_depend>python3-dev</build_depend>
  <build_export_depend>message_runtime</build_export_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rosbash</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <!-- map_loader and scenario_player read maps and tracks with the training package's readers -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-pandas</exec_depend>
  <exec_depend>python3-pyproj</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- LCM's Python module for LCM subscribers (no Debian package: rosdep/gohome.yaml, pip) -->
  <exec_depend>python3-lcm-pip</exec_depend>
  <!-- only for demo.launch rviz:=true -->
  <exec_depend>rviz</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
