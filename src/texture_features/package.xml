<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>texture_features</name>
  <version>0.1.0</version>
  <description>Tactile texture descriptors per exploration trial, live from /rh/tactile and offline from the real dataset, CSV files and rosbag2 bags, through one code path.</description>
  <maintainer email="maintainers@tactile-transfer.example.org">Tactile transfer maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>tactile_interfaces</exec_depend>
  <exec_depend>tactile_common</exec_depend>
  <exec_depend>tactile_bags</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- rosbags is on PyPI only (requirements.lock pins it) -->
  <exec_depend>python3-rosbags-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
