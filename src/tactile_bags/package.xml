<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tactile_bags</name>
  <version>0.1.0</version>
  <description>Recording, replaying, repairing and converting the tactile graph's rosbag2 bags with the pure-Python rosbags library: bag_recorder, bag_replay, bag_reindex and recording_to_bag (a BioTac recording, npz or CSV, as a bag).</description>
  <maintainer email="maintainers@tactile-transfer.example.org">Tactile transfer maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <!-- recorded /joint_states -->
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>tactile_interfaces</exec_depend>
  <exec_depend>tactile_common</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-apsw</exec_depend>
  <!-- recording_to_bag's frame arrays -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-ruamel.yaml</exec_depend>
  <!-- rosbags is on PyPI only (requirements.lock pins it) -->
  <exec_depend>python3-rosbags-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
