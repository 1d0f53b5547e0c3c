<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>we_filter</name>
  <version>0.1.0</version>
  <description>WE-Filter (work-energy) shared-control filter, its baselines, its session and its ROS 2 node (bags and the offline replay: we_bags).</description>
  <maintainer email="we-filter@example.org">WE-Filter maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <!-- we_filter.messages imports the message classes of the node's topics by name -->
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- Only for the we_numeric mode (we_filter.numeric, the numerical solution of the filter's
       problem), which imports scipy lazily: the other modes never load it. -->
  <exec_depend>python3-scipy</exec_depend>
  <!-- we_common: parameters, interfaces, geometry, node_main; in the tests, the rclpy fixtures -->
  <exec_depend>we_common</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
