<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tactile_common</name>
  <version>0.1.0</version>
  <description>Plumbing every package of the tactile graph shares: the BioTac frame layout, the one BiotacAll encoder and decoder (CDR fast path included), the topics' QoS profiles, the nodes' parameter tables, main and diagnostics, the synchronous service client, the single-node launch description, atomic writes and bounded reads, and the rosbags type store of tactile_interfaces.</description>
  <maintainer email="maintainers@tactile-transfer.example.org">Tactile transfer maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- the rclpy layer (qos.py, client.py, node.py, launch.py); the other modules are pure Python -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>tactile_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- rosbags is on PyPI only (requirements.lock pins it) -->
  <exec_depend>python3-rosbags-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
