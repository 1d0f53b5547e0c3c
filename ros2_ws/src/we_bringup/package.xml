<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>we_bringup</name>
  <version>0.1.0</version>
  <description>Bringup of the WE-Filter pipeline: its one description, the launch file, a runner for installs without ros2 launch, a rosbag2 recorder and player.</description>
  <maintainer email="we-filter@example.org">WE-Filter maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>we_common</exec_depend>
  <exec_depend>we_filter</exec_depend>
  <exec_depend>hand_tracker</exec_depend>
  <exec_depend>robot_policy</exec_depend>
  <exec_depend>sim_robot</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
