<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>sim_operator</name>
  <version>0.1.0</version>
  <description>A simulated human operator (profiles, the hand tracker's measured noise, adaptation) as a ROS 2 node that publishes the operator's twist and gripper command as the hand tracker does; the one operator model of the live pipeline and the evaluation.</description>
  <maintainer email="we-filter@example.org">WE-Filter maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <!-- we_common: the scene layout, the tracker's twist shaping, geometry, interfaces,
       parameters, node_main; in the tests, the rclpy fixtures -->
  <exec_depend>we_common</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
