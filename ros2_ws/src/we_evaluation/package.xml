<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>we_evaluation</name>
  <version>0.1.0</version>
  <description>Closed-loop evaluation of the shared-control filters (Table I): simulated operators, scripted scenarios, statistics, plots; the we_eval and we_demo commands.</description>
  <maintainer email="we-filter@example.org">WE-Filter maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- The evaluation drives the sessions the nodes run: the filters, the planner, the arm, and
       the hand tracker (tracker_noise measures its noise on the hand photographs). -->
  <exec_depend>we_common</exec_depend>
  <exec_depend>we_filter</exec_depend>
  <exec_depend>we_bags</exec_depend>
  <exec_depend>robot_policy</exec_depend>
  <exec_depend>sim_robot</exec_depend>
  <exec_depend>hand_tracker</exec_depend>
  <!-- sim_operator: the simulated operator model (one implementation with the live node) -->
  <exec_depend>sim_operator</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <!-- Dask's distributed package (we_eval and we_sweep with scheduler, a Dask cluster) has no
       rosdep key: requirements.txt pins it and pip installs it; without it the local pool runs. -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <!-- A pip-backed rosdep key, pinned in requirements.txt: test_bags reads the recorded bags
       with rosbags itself (bags.py writes them through we_bags.bag_io). -->
  <test_depend>python3-rosbags-pip</test_depend>
  <!-- A pip-backed rosdep key, pinned in requirements-mediapipe.txt: the tracker-noise tests
       that run MediaPipe skip without it (hand_tracker declares it for its detector). -->
  <test_depend>python3-mediapipe-pip</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
