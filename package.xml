<?xml version="1.0"?>
<package format="3">
  <name>lava_forecast</name>
  <version>0.1.0</version>
  <description>
    Lava-flow forecasting faster than real time: the Green's-function viscous lava model of Kedadry &amp;
    Cordonnier (2024) on real terrain, with a CPU and a CUDA backend, an offline CLI and a roscpp node.
  </description>
  <maintainer email="lava_forecast@example.org">lava_forecast developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>roscpp</depend>
  <depend>roslib</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>std_srvs</depend>
  <depend>tf2_ros</depend>
  <depend>message_filters</depend>
  <depend>diagnostic_updater</depend>
  <depend>actionlib</depend>
  <depend>actionlib_msgs</depend>
  <depend>dynamic_reconfigure</depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <depend>gdal</depend>
  <depend>yaml-cpp</depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rospkg</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>tf2</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>rosbag</exec_depend>  <!-- demo.launch bag:=FILE records the observer's messages -->
  <depend>libcairo2-dev</depend>
  <test_depend>rostest</test_depend>
  <test_depend>rosbag</test_depend>
  <test_depend>gtest</test_depend>
</package>
