<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>we_bags</name>
  <version>0.1.0</version>
  <description>rosbag2 bags for the WE-Filter without ROS: reading and writing, integrity checks, the offline replay we_filter_replay and replay.launch.py.</description>
  <maintainer email="we-filter@example.org">WE-Filter maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- A pip-backed rosdep key; the version is pinned in requirements.txt (`make setup`, and the
       pip step of docker/Dockerfile, which skips the key in rosdep): rosbags==0.10.9, with which
       we_bags reads and writes bags without ROS. -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- The mcap library (mcap==1.6.0, requirements.txt) writes and reads the mcap files; it has no
       rosdep key (no python3-mcap, no python3-mcap-pip), so it is pinned, not declared. -->
  <!-- replay: rcl reads its ROS arguments (a private rclpy context and node) -->
  <exec_depend>rclpy</exec_depend>
  <!-- replay: the filter's session, its parameters and message readers -->
  <exec_depend>we_common</exec_depend>
  <exec_depend>we_filter</exec_depend>
  <!-- launch/replay.launch.py runs we_filter_node, ros2 bag play and ros2 bag record (mcap) -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ros2launch</exec_depend>
  <exec_depend>ros2bag</exec_depend>
  <exec_depend>rosbag2_storage_mcap</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-numpy</test_depend>
  <test_depend>python3-yaml</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
