<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>transfer_learner</name>
  <version>0.1.0</version>
  <description>Prior LS-SVM texture models, Multi-KT prior selection and online passive-aggressive learning with prior-augmented features, served over ROS 2 services and topics.</description>
  <maintainer email="maintainers@tactile-transfer.example.org">Tactile transfer maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>tactile_interfaces</exec_depend>
  <exec_depend>tactile_common</exec_depend>
  <exec_depend>texture_features</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numba</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
