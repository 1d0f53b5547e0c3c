"""An operator who lets go: one zero twist, then nothing (teleop_twist_joy sends exactly that when
the enable button is released). Found while building the fault matrix; kept here, ROS-free, on
the filter session as the node drives it (inputs on arrival, the watchdog every 10 ms).

The arm should stop as soon as the output limiter allows: within the stop ramp from the command
it had (``‖v‖ / max_linear_accel``) plus two watchdog periods (the tick that begins the ramp may
come one period after the zero, and its last step one period late). With the limiter on, the
session's human step moves towards the operator's zero only once (by ``max_linear_accel · dt``,
dt the 1 ms since the previous command of a 1 kHz source). It used to wait there for the
dead-man's early stop (the command stayed at 0.295 m/s for about 130 ms); now the watchdog goes
on towards the filter's last output ("catch-up") on every tick.
"""

from __future__ import annotations

import numpy as np
from we_filter.parameters import FilterSessionConfig
from we_filter.session import WATCHDOG_PERIOD_NS, FilterSession
from we_filter.stamped import StampedTwist

MS = 1_000_000
FRAME = "panda_link0"
SPEED = np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0])


def test_a_single_zero_twist_from_a_1khz_operator_stops_the_arm_within_the_stop_ramp():
    config = FilterSessionConfig()
    session = FilterSession(config)
    t = 1_000_000 * MS
    for _ in range(300):  # 0.3 s of a 1 kHz joystick at 0.3 m/s, the planner agreeing
        session.on_robot_twist(StampedTwist(t, FRAME, SPEED), t)
        session.on_human_twist(StampedTwist(t, FRAME, SPEED), t)
        t += MS
    released = t
    session.on_human_twist(StampedTwist(t, FRAME, np.zeros(6)), t)
    stopped = None
    while t < released + 400 * MS and stopped is None:
        t += WATCHDOG_PERIOD_NS
        out = session.tick(t)
        if out.twist is not None and not out.twist.twist.any():
            stopped = t
    assert stopped is not None, "no zero twist within 0.4 s"
    bound_ns = (float(SPEED[0]) / config.max_linear_accel) * 1e9 + 2 * WATCHDOG_PERIOD_NS
    assert stopped - released <= bound_ns, f"stopped {(stopped - released) / MS:.0f} ms after"
