<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>we_common</name>
  <version>0.1.0</version>
  <description>Shared base of the WE-Filter packages: DDS isolation on one machine and the pytest fixtures of the node tests (no node, no project dependency).</description>
  <maintainer email="we-filter@example.org">WE-Filter maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- node_main imports rclpy; testing imports rclpy and rosgraph_msgs lazily, in its fixtures. -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>python3-pytest</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <!-- test/: the talker and listener of the DDS isolation tests -->
  <test_depend>std_msgs</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
