"""sim_operator: a simulated human operator, the one model of the live pipeline and the evaluation.

* :mod:`sim_operator.operator`: :class:`SimulatedOperator`, observations of the arm in, the
  action ``u_H`` out (the model and its assumptions, adaptation included);
* :mod:`sim_operator.profiles`: the operator profiles;
* :mod:`sim_operator.task`: the task geometry it steers by, from ``we_common.scene_layout``;
* :mod:`sim_operator.jitter` and :mod:`sim_operator.tracker_noise`: the hand tracker's measured
  jitter, dead band and limits (profile ``tracker_noise``);
* :mod:`sim_operator.session`: the node's logic without ROS (messages as plain data);
* :mod:`sim_operator.sim_operator_node`: the thin rclpy node ``sim_operator_node``.
"""

from sim_operator.errors import SimOperatorError
from sim_operator.jitter import TrackerJitter
from sim_operator.operator import OperatorObservation, OperatorPhase, SimulatedOperator
from sim_operator.profiles import DEFAULT_PROFILES, PROFILES, OperatorProfile, profile_by_name
from sim_operator.task import OperatorTask, scene_task

__all__ = [
    "DEFAULT_PROFILES",
    "PROFILES",
    "OperatorObservation",
    "OperatorPhase",
    "OperatorProfile",
    "OperatorTask",
    "SimOperatorError",
    "SimulatedOperator",
    "TrackerJitter",
    "profile_by_name",
    "scene_task",
]
