"""sim_robot and robot_policy as processes, robot_twist relayed as filtered_twist by the test.

The two nodes run with the command lines of we_pipeline (:func:`we_bringup.runner.node_command`:
their parameter files, then ``use_sim_time:=true``), as executables: the arm publishes /clock and
the planner runs on that simulated time. The arm runs a few times faster than real time, slow
enough that the loop through three processes stays within the arm's command timeout.
"""

from __future__ import annotations

import json
import os

import pytest
from geometry_msgs.msg import TwistStamped
from std_msgs.msg import Float64, String
from we_bringup.pipeline import PIPELINE
from we_bringup.runner import ProcessGroup, node_command

REAL_TIME_FACTOR = 4.0


@pytest.mark.slow
def test_planner_node_drives_the_sim_node_to_success(make_node, spin_until, tmp_path):
    arguments = PIPELINE.argument_values(use_sim_time="true")
    overrides = {
        "sim_robot": {"real_time_factor": REAL_TIME_FACTOR, "camera_rate_hz": 0.0},
        "robot_policy": {"goal_noise_m": 0.0},
    }
    commands = [
        node_command(
            PIPELINE.node(label),
            arguments,
            namespace=PIPELINE.namespace,
            extra_parameters=parameters,
        )
        for label, parameters in overrides.items()
    ]
    relay = make_node("relay", namespace=PIPELINE.namespace)
    twist_out = relay.create_publisher(TwistStamped, "filtered_twist", 10)
    gripper_out = relay.create_publisher(Float64, "filtered_gripper", 10)
    relay.create_subscription(TwistStamped, "robot_twist", twist_out.publish, 10)
    relay.create_subscription(Float64, "robot_gripper", gripper_out.publish, 10)
    statuses = []
    relay.create_subscription(
        String, "task_status", lambda m: statuses.append(json.loads(m.data)), 10
    )

    with ProcessGroup(commands, env=os.environ, log_dir=tmp_path) as group:
        group.start()
        spin_until(
            lambda: (statuses and statuses[-1]["done"]) or group.exited(),
            timeout_sec=240.0,
            max_iterations=10_000_000,
        )
        exited_early = group.exited()
        reports = group.stop()

    logs = {label: group.log_path(label).read_text(errors="replace")[-2000:] for label in overrides}
    assert not exited_early, f"{exited_early} exited during the episode: {logs}"
    assert statuses, f"no task status; logs: {logs}"
    final = statuses[-1]
    assert final["done"], f"no end of the episode: {final}; logs: {logs}"
    assert final["success"], final
    assert final["completion_time"] < 60.0
    assert all(r.clean for r in reports), [r.describe() for r in reports]
