<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>sim_robot</name>
  <version>0.1.0</version>
  <description>PyBullet Franka Panda stand-in for the arm, its task monitor, and the closed-loop evaluation.</description>
  <maintainer email="we-filter@example.org">WE-Filter maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- A pip-backed rosdep key; the version is pinned in requirements.txt (`make setup`, and the
       pip step of docker/Dockerfile, which skips the key in rosdep): pybullet==3.2.7, which ships
       pybullet_data (the Panda, table and tray models). -->
  <exec_depend>python3-pybullet-pip</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>we_filter</exec_depend>
  <exec_depend>robot_policy</exec_depend>

  <!-- launch/sim_robot.launch.py (the whole pipeline is we_bringup's teleop_sim.launch.py) -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ros2launch</exec_depend>

  <!-- test/conftest.py: the node-test fixtures (real rclpy, DDS isolation) -->
  <!-- we_common: node_main (every executable's main) and, in the tests, the rclpy fixtures -->
  <exec_depend>we_common</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-yaml</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>
  <!-- tests/ros (launch_testing in the ROS 2 image) -->
  <test_depend>launch_testing</test_depend>
  <test_depend>ament_index_python</test_depend>
  <test_depend>python3-opencv</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
