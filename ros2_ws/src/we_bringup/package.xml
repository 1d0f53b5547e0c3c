<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>we_bringup</name>
  <version>0.1.0</version>
  <description>Bringup of the WE-Filter pipeline: its one description, the launch files and per-node parameter files, a runner for installs without ros2 launch, a rosbag2 recorder and player.</description>
  <maintainer email="we-filter@example.org">WE-Filter maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- the project's packages: pipeline.py and summary.py (we_filter), video.py (hand_tracker's
       MediaPipe detector), runner.py (we_common.dds); the pipeline and the launch files run the
       executables of all four node packages -->
  <exec_depend>we_common</exec_depend>
  <exec_depend>we_filter</exec_depend>
  <!-- bag reading and writing: the recorder, the player, the summary -->
  <exec_depend>we_bags</exec_depend>
  <exec_depend>hand_tracker</exec_depend>
  <exec_depend>robot_policy</exec_depend>
  <exec_depend>sim_robot</exec_depend>
  <!-- we_pipeline's default operator (sim_operator_node) -->
  <exec_depend>sim_operator</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <!-- the recorder and the player import the message classes of what they move on demand -->
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <!-- the episode supervisor calls the nodes' ~/reset (std_srvs/Trigger) -->
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <!-- we_pipeline's episode plots (we_bringup.episode_plot) -->
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- A pip-backed rosdep key; the version is pinned in requirements.txt. -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- episode_render.py poses sim_robot's scene in a PyBullet client of its own (pip-backed). -->
  <exec_depend>python3-pybullet-pip</exec_depend>
  <!-- launch/: teleop_sim.launch.py and one launch file per node (we_bringup.launching);
       replay.launch.py is we_bags' -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ros2launch</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>tf2_msgs</test_depend>
  <!-- tests/ros: launch_testing of teleop_sim.launch.py and we_bags' replay.launch.py in the ROS 2 image -->
  <test_depend>launch_testing</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
