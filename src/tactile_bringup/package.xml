<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tactile_bringup</name>
  <version>0.1.0</version>
  <description>Launch files and a process supervisor that start the whole tactile graph (simulator, feature node, learner), and the end-to-end demo of the paper's scenario.</description>
  <maintainer email="maintainers@tactile-transfer.example.org">Tactile transfer maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <!-- the demo reads its goals' status (GoalStatus) -->
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>tactile_interfaces</exec_depend>
  <exec_depend>tactile_common</exec_depend>
  <exec_depend>biotac_driver_sim</exec_depend>
  <exec_depend>texture_features</exec_depend>
  <exec_depend>transfer_learner</exec_depend>
  <exec_depend>tactile_bags</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- the demo's figure -->
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
