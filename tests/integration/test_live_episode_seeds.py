"""Live episode k meets the offline evaluation's episode k: the same scene, goal noise and operator.

``we_pipeline --seed S`` passes ``S`` as the ``seed`` of sim_robot, robot_policy and sim_operator;
each node, after k calls of its ``~/reset`` (the runner's resets between episodes), takes episode
k's seeds from ``we_common.episode_seeds(S, k)``, the function ``we_eval --seed S`` builds its
episode k with (:class:`we_evaluation.episode.ClosedLoop`). Here the nodes run on real rclpy and
are reset through their service callbacks; the evaluation's episodes are built, not run.
"""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.parameter import Parameter
from robot_policy.robot_policy_node import RobotPolicyNode
from sim_operator.sim_operator_node import SimOperatorNode
from sim_robot.sim_robot_node import SimRobotNode
from std_srvs.srv import Trigger
from we_common.episode_seeds import episode_seeds
from we_evaluation.episode import ClosedLoop, EpisodeSpec

SEED = 5
EPISODES = range(4)


def _offline(index: int) -> tuple[int, np.ndarray, np.ndarray]:
    loop = ClosedLoop(EpisodeSpec(mode="we", index=index, seed=SEED, profile="careful"))
    try:
        planner = loop.policy.planner
        return loop.arm.sim.seed, planner.pick_position, planner.place_position
    finally:
        loop.close()


def _reset(node) -> str:
    response = node._on_reset(Trigger.Request(), Trigger.Response())
    assert response.success, response.message
    return response.message


@pytest.fixture
def nodes(make_node):
    seed = [Parameter("seed", value=SEED)]
    return (
        make_node(SimRobotNode, parameter_overrides=seed),
        make_node(RobotPolicyNode, parameter_overrides=seed),
        make_node(SimOperatorNode, parameter_overrides=seed),
    )


def test_the_nodes_episodes_0_to_3_take_the_offline_evaluations_seeds(nodes):
    sim, policy, operator = nodes
    for k in EPISODES:
        if k > 0:
            for node in nodes[:2]:
                _reset(node)
            assert _reset(operator).endswith(f"restarted for episode {k} of seed {SEED}")
        scene, pick, place = _offline(k)
        assert sim._sim.seed == scene == episode_seeds(SEED, k).scene
        np.testing.assert_array_equal(policy._session.planner.pick_position, pick)
        np.testing.assert_array_equal(policy._session.planner.place_position, place)
        assert operator.session.seed == SEED
