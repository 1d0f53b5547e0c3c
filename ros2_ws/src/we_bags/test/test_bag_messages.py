"""Messages built for bags (the rosbags Jazzy typestore) read back as the node's rclpy ones do."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
from we_bags.bag_io import TYPESTORE, debug_msg, diagnostics_msg, float64_msg, twist_msg
from we_bags.bag_io import twist_stamped_msg as stamped
from we_filter.messages import FLOAT64, TWIST, TWIST_STAMPED, reader
from we_filter.parameters import FilterSessionConfig
from we_filter.session import FilterSession
from we_filter.stamped import StampedScalar, StampedTwist

S = 1_000_000_000
VEC = np.array([0.1, -0.2, 0.3, -0.4, 0.5, -0.6])


def test_a_stamped_twist_for_a_bag_reads_back_unchanged():
    plain = StampedTwist(5 * S + 11, "panda_link0", VEC)
    msg = stamped(plain)
    assert type(msg) is TYPESTORE.types[TWIST_STAMPED]
    back = reader(TWIST_STAMPED)(msg, 0)
    assert (back.stamp_ns, back.frame_id) == (plain.stamp_ns, "panda_link0")
    np.testing.assert_array_equal(back.twist, VEC)


def test_a_bag_message_without_header_takes_the_receive_time():
    twist = reader(TWIST)(twist_msg(VEC), 7)
    assert (twist.stamp_ns, twist.frame_id) == (7, "")
    np.testing.assert_array_equal(twist.twist, VEC)
    assert reader(FLOAT64)(float64_msg(StampedScalar(3, 0.25)), 9) == StampedScalar(9, 0.25)


def test_debug_and_diagnostics_for_a_bag_carry_the_sessions_fields():
    session = FilterSession(FilterSessionConfig(mode="mda"))
    session.on_robot_twist(StampedTwist(S, "panda_link0", VEC), S)
    out = session.on_human_twist(StampedTwist(S + 1, "panda_link0", VEC * 0.5), S + 1)
    debug = debug_msg(out.debug)
    assert [(d.label, d.size, d.stride) for d in debug.layout.dim] == list(out.debug.layout())
    np.testing.assert_array_equal(np.asarray(debug.data), out.debug.data())
    report = session.diagnostics(2 * S)
    (status,) = diagnostics_msg(report, "we_filter: filter").status
    assert [(kv.key, kv.value) for kv in status.values] == report.key_values()
    assert status.message == report.message


def test_the_replay_imports_no_scipy_and_we_filter_imports_no_bag_library():
    code = (
        "import sys, we_filter, we_filter.session, we_filter.we_filter_node\n"
        "print(sorted({k.split('.')[0] for k in sys.modules} & {'rosbags', 'mcap'}))\n"
        "import we_bags.replay\n"
        "print(any(k.split('.')[0] == 'scipy' for k in sys.modules))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    assert out.stdout.split("\n")[:2] == ["[]", "False"]
