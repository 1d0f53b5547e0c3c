"""The pipeline's topic names and frame ids, defined once.

Topic names are relative (the pipeline runs in a namespace, ``/teleop`` by default) except the
global ones, which ROS tools expect at the root. Every node, the recorder, the bag writers of the
evaluation and the tests take their names from here; a node's topics can still be remapped with
``--ros-args -r``.

Types (for the reader; the nodes' message modules build them):

========================  ==================================  ==================================
topic                     type                                publisher
========================  ==================================  ==================================
``human_twist``           geometry_msgs/TwistStamped          hand_tracker (u_H, linear m/s,
                                                              angular rad/s, :data:`BASE_FRAME`)
``human_gripper``         std_msgs/Float64                    hand_tracker (m/s)
``hand_pose``             geometry_msgs/PoseStamped           hand_tracker (camera frame)
``hand_tracked``          std_msgs/Bool                       hand_tracker
                                                              (sim_operator, the simulated
                                                              operator, publishes human_twist,
                                                              human_gripper and hand_tracked
                                                              in the tracker's place)
``hand_image``            sensor_msgs/Image                   hand_tracker (annotated, optional)
``hand_camera/image_raw``  sensor_msgs/Image                   the operator camera (hand_tracker's
                                                              input when it has no OpenCV source)
``hand_camera/depth/...`` sensor_msgs/Image (16UC1, 32FC1)    the aligned depth (``image_raw``)
``robot_twist``           geometry_msgs/TwistStamped          robot_policy (u_R)
``robot_gripper``         std_msgs/Float64                    robot_policy
``filtered_twist``        geometry_msgs/TwistStamped          we_filter (u_con)
``filtered_gripper``      std_msgs/Float64                    we_filter
``filter_debug``          std_msgs/Float64MultiArray          we_filter
``ee_pose``               geometry_msgs/PoseStamped           sim_robot (:data:`BASE_FRAME`)
``gripper_opening``       std_msgs/Float64                    sim_robot (m)
``task_status``           std_msgs/String (JSON object)       sim_robot
``object_pose``           geometry_msgs/PoseStamped           sim_robot (:data:`BASE_FRAME`)
``camera/image_raw``      sensor_msgs/Image                   sim_robot (:data:`SIM_CAMERA_FRAME`)
``/joint_states``         sensor_msgs/JointState              sim_robot
``/clock``                rosgraph_msgs/Clock                 sim_robot (use_sim_time runs)
``/diagnostics``          diagnostic_msgs/DiagnosticArray     we_filter
========================  ==================================  ==================================
"""

__all__ = [
    "BASE_FRAME",
    "CLOCK",
    "CAMERA_IMAGE",
    "DEFAULT_NAMESPACE",
    "DIAGNOSTICS",
    "EE_POSE",
    "FILTERED_GRIPPER",
    "FILTERED_TWIST",
    "FILTER_DEBUG",
    "GLOBAL_TOPICS",
    "GRIPPER_OPENING",
    "HAND_CAMERA_DEPTH",
    "HAND_CAMERA_FRAME",
    "HAND_CAMERA_IMAGE",
    "HAND_IMAGE",
    "HAND_POSE",
    "HAND_TRACKED",
    "HUMAN_GRIPPER",
    "HUMAN_TWIST",
    "JOINT_STATES",
    "OBJECT_POSE",
    "ROBOT_GRIPPER",
    "ROBOT_TWIST",
    "SIM_CAMERA_FRAME",
    "TASK_STATUS",
]

DEFAULT_NAMESPACE = "/teleop"

HUMAN_TWIST = "human_twist"
HUMAN_GRIPPER = "human_gripper"
HAND_POSE = "hand_pose"
HAND_TRACKED = "hand_tracked"
HAND_IMAGE = "hand_image"
HAND_CAMERA_IMAGE = "hand_camera/image_raw"
HAND_CAMERA_DEPTH = "hand_camera/depth/image_raw"
ROBOT_TWIST = "robot_twist"
ROBOT_GRIPPER = "robot_gripper"
FILTERED_TWIST = "filtered_twist"
FILTERED_GRIPPER = "filtered_gripper"
FILTER_DEBUG = "filter_debug"
EE_POSE = "ee_pose"
GRIPPER_OPENING = "gripper_opening"
TASK_STATUS = "task_status"
OBJECT_POSE = "object_pose"
CAMERA_IMAGE = "camera/image_raw"
JOINT_STATES = "/joint_states"
CLOCK = "/clock"
DIAGNOSTICS = "/diagnostics"
GLOBAL_TOPICS = (CLOCK, DIAGNOSTICS, JOINT_STATES)

BASE_FRAME = "panda_link0"
"""The Panda's base link: the frame of every twist and of the arm's poses."""
HAND_CAMERA_FRAME = "hand_camera_optical_frame"
"""The operator camera's optical frame: hand poses from a source whose images carry none."""
SIM_CAMERA_FRAME = "sim_camera_optical_frame"
"""The simulated scene camera's optical frame (sim_robot's ``camera/image_raw``)."""
