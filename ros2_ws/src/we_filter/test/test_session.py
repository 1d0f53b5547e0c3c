"""FilterSession: the filter node's behaviour and every safety rule, without ROS."""

from __future__ import annotations

import itertools
import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from we_common.geometry import clamp_norm
from we_filter.errors import WEFilterError
from we_filter.factory import make_filter
from we_filter.limiter import MAX_STEP_S, vector_norm
from we_filter.output_state import State
from we_filter.parameters import NODE_MODES, FilterSessionConfig
from we_filter.session import (
    DEBUG_ROWS,
    TWIST_LABELS,
    WATCHDOG_PERIOD_S,
    FilterSession,
    SessionOutput,
)
from we_filter.stamped import StampedScalar, StampedTwist

S = 1_000_000_000  # ns per second
MS = 1_000_000
T0 = 100 * S
FRAME = "panda_link0"
WATCHDOG_NS = round(WATCHDOG_PERIOD_S * S)
H = np.array([0.1, -0.05, 0.02, 0.2, -0.1, 0.05])
R = np.array([0.08, 0.04, 0.02, 0.1, 0.1, -0.05])


def tw(t_ns: int, vec=H, frame: str = FRAME) -> StampedTwist:
    return StampedTwist(t_ns, frame, np.asarray(vec, dtype=float))


# The rules below were written before the output limiter and the empty frame_id default: their
# sessions keep the limiter off and frame_id FRAME unless a test says otherwise. The behaviour of
# the defaults (limiter on, first frame seen) is tested under "output limiter" and "frames".
LIMITER_OFF = {"max_linear_accel": 0.0, "max_angular_accel": 0.0}
A_LIN, A_ANG = 5.0, 10.0  # the defaults
FAST = np.array([0.5, 0.0, 0.0, 0.0, 0.0, 1.0])  # the default max_linear and max_angular


def session(**params) -> FilterSession:
    return FilterSession(
        FilterSessionConfig.from_parameters({"frame_id": FRAME, **LIMITER_OFF, **params})
    )


def primed(**params) -> FilterSession:
    """A session with a fresh robot twist at T0."""
    s = session(**params)
    s.on_robot_twist(tw(T0, R), T0)
    return s


# ---------------------------------------------------------------- the filter step


@pytest.mark.parametrize("mode", ["we", "mda", "ocip_robot", "passthrough"])
def test_each_human_twist_is_one_core_filter_step_with_the_latest_robot_twist(mode):
    s = session(mode=mode, max_linear=3.0, max_angular=6.0)  # the clamp never acts here
    ref = make_filter(mode, dof=6)
    rng = np.random.default_rng(1)
    t = T0
    for _ in range(40):
        t += 10 * MS
        u_r = rng.normal(0, 0.1, 6)
        s.on_robot_twist(tw(t, u_r), t)
        t += 5 * MS
        s.on_robot_twist(tw(t, u_r * 0.5), t)  # only the latest counts
        t += 5 * MS
        u_h = rng.normal(0, 0.1, 6)
        out = s.on_human_twist(tw(t, u_h), t)
        expected = ref.step(u_h, u_r * 0.5)
        np.testing.assert_array_equal(out.twist.twist, expected.u_con)
        np.testing.assert_array_equal(out.debug.accepted, expected.accepted)
        np.testing.assert_array_equal(out.debug.e_r, expected.e_r)
        np.testing.assert_array_equal(out.debug.effort, expected.effort)


def test_mig_runs_in_code_with_the_task_cost_gradient_forwarded():
    s = FilterSession(
        FilterSessionConfig(mode="mig", max_linear=3.0, max_angular=6.0, **LIMITER_OFF)
    )
    s.on_robot_twist(tw(T0, R), T0)
    grad = -H  # a cost that the human's action decreases
    out = s.on_human_twist(tw(T0 + MS), T0 + MS, grad=grad)
    expected = make_filter("mig", dof=6).step(H, R, grad=grad)
    np.testing.assert_array_equal(out.twist.twist, expected.u_con)
    np.testing.assert_array_equal(out.debug.accepted, expected.accepted)


def test_mig_is_not_a_node_parameter_value():
    with pytest.raises(WEFilterError, match="'mode' = 'mig' is not one of"):
        FilterSessionConfig().with_changes({"mode": "mig"})


def test_we_mode_passes_masses_bound_and_tolerance_to_the_core_filter():
    params = {"m_r": 2.0, "m_h": 0.3, "e_bound": 0.5, "tolerance": 0.05}
    s = primed(**params)
    ref = make_filter("we", dof=6, **params)
    ref_out = ref.step(H, R)
    out = s.on_human_twist(tw(T0 + MS), T0 + MS)
    np.testing.assert_array_equal(out.debug.effort, ref_out.effort)
    np.testing.assert_array_equal(out.twist.twist, ref_out.u_con)


def test_robot_twist_alone_publishes_nothing():
    s = session()
    out = s.on_robot_twist(tw(T0, R), T0)
    assert out == SessionOutput()


def test_output_carries_the_input_frame_and_by_default_the_clock_stamp():
    s = primed()
    out = s.on_human_twist(tw(T0 - 20 * MS), T0 + 3 * MS)
    assert out.twist.frame_id == FRAME
    assert out.twist.stamp_ns == T0 + 3 * MS


def test_output_stamp_human_takes_the_human_input_stamp():
    s = primed(output_stamp="human")
    out = s.on_human_twist(tw(T0 - 20 * MS), T0 + 3 * MS)
    assert out.twist.stamp_ns == T0 - 20 * MS


def test_debug_layout_labels_rows_and_dofs_row_major():
    out = primed().on_human_twist(tw(T0 + MS), T0 + MS)
    (rows, n_rows, stride0), (dofs, n_dof, stride1) = out.debug.layout()
    assert rows.split(",") == list(DEBUG_ROWS)
    assert dofs.split(",") == list(TWIST_LABELS)
    assert (n_rows, stride0, n_dof, stride1) == (4, 24, 6, 6)
    data = np.array(out.debug.data()).reshape(4, 6)
    np.testing.assert_array_equal(data[0], out.debug.e_r)
    np.testing.assert_array_equal(data[2], out.debug.effort)
    np.testing.assert_array_equal(data[3], out.debug.accepted.astype(float))


def test_debug_wanted_false_leaves_out_the_debug_record_and_changes_nothing_else():
    rng = np.random.default_rng(7)
    config = {"max_linear_accel": A_LIN, "max_angular_accel": A_ANG}  # the limiter acts too
    with_debug, without = primed(**config), primed(**config)
    without.debug_wanted = False
    huge = np.full(6, 1.7e308)  # a saturated step still counts without its record
    for k in range(30):
        t = T0 + (k + 1) * 17 * MS
        u_h, u_r = (huge if k == 20 else rng.normal(0, 0.2, 6)), rng.normal(0, 0.2, 6)
        outs = []
        for s in (with_debug, without):
            s.on_robot_twist(tw(t, u_r), t)
            outs.append(s.on_human_twist(tw(t, u_h), t))
        a, b = outs
        assert a.debug is not None
        assert b.debug is None
        np.testing.assert_array_equal(a.twist.twist, b.twist.twist)
        assert a.events == b.events
    assert with_debug.debug_wanted
    assert not without.debug_wanted
    assert with_debug.counters == without.counters
    assert without.counters["debug_saturated"] > 0


# ---------------------------------------------------------------- robot input rules


def test_missing_robot_twist_publishes_zero_not_the_human_command():
    s = session(mode="passthrough")
    out = s.on_human_twist(tw(T0), T0)
    np.testing.assert_array_equal(out.twist.twist, np.zeros(6))
    assert out.debug is None
    assert s.counters["stale_robot"] == 1


def test_stale_robot_twist_publishes_zero():
    s = primed(mode="passthrough", robot_timeout_s=0.1)
    fresh = s.on_human_twist(tw(T0 + 99 * MS), T0 + 99 * MS)
    np.testing.assert_array_equal(fresh.twist.twist, H)
    stale = s.on_human_twist(tw(T0 + 100 * MS), T0 + 100 * MS)
    np.testing.assert_array_equal(stale.twist.twist, np.zeros(6))
    assert s.counters["stale_robot"] == 1
    assert stale.events[0].level == "warn"


def test_no_repeat_is_sent_past_the_robot_deadline_the_watchdog_stops_there():
    # Limiter off: nothing anticipates the robot's deadline, so the watchdog must stop at it.
    s = primed(mode="passthrough", robot_timeout_s=0.1, human_timeout_s=0.5)
    s.on_human_twist(tw(T0 + 30 * MS), T0 + 30 * MS)
    assert s.deadline_ns() == T0 + 80 * MS  # the repeat, before the robot deadline
    np.testing.assert_array_equal(s.tick(T0 + 80 * MS).twist.twist, H)
    assert s.deadline_ns() == T0 + 100 * MS  # the robot deadline, before the next repeat
    stop = s.tick(T0 + 100 * MS)
    np.testing.assert_array_equal(stop.twist.twist, np.zeros(6))
    assert s.counters["stale_robot"] == 1
    later = [s.tick(t).twist for t in range(T0 + 110 * MS, T0 + 600 * MS, WATCHDOG_NS)]
    assert all(out is None or not out.twist.any() for out in later)


def test_robot_staleness_is_measured_from_its_stamp_not_its_arrival():
    s = session(mode="passthrough", robot_timeout_s=0.1)
    s.on_robot_twist(tw(T0 - 150 * MS, R), T0)  # arrives late
    out = s.on_human_twist(tw(T0 + MS), T0 + MS)
    np.testing.assert_array_equal(out.twist.twist, np.zeros(6))


def test_stale_robot_step_resets_the_filter_state_to_the_zero_it_published():
    s = primed(robot_timeout_s=0.1)
    s.on_human_twist(tw(T0 + MS), T0 + MS)
    s.on_human_twist(tw(T0 + 200 * MS), T0 + 200 * MS)  # robot stale: zero
    s.on_robot_twist(tw(T0 + 210 * MS, R), T0 + 210 * MS)
    out = s.on_human_twist(tw(T0 + 220 * MS), T0 + 220 * MS)
    fresh = make_filter("we", dof=6).step(H, R)
    np.testing.assert_array_equal(out.twist.twist, fresh.u_con)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_robot_twist_is_dropped_and_the_previous_one_kept(bad):
    s = primed(mode="ocip_robot")
    out = s.on_robot_twist(tw(T0 + MS, [bad, 0, 0, 0, 0, 0]), T0 + MS)
    assert out.twist is None
    assert s.counters["dropped_nonfinite"] == 1
    step = s.on_human_twist(tw(T0 + 2 * MS), T0 + 2 * MS)
    expected = make_filter("ocip_robot", dof=6).step(H, R)
    np.testing.assert_array_equal(step.twist.twist, expected.u_con)


# ---------------------------------------------------------------- human input rules


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_human_twist_is_dropped_counted_and_leaves_the_state_alone(bad):
    s = primed()
    ref = make_filter("we", dof=6)
    s.on_human_twist(tw(T0 + MS), T0 + MS)
    ref.step(H, R)
    out = s.on_human_twist(tw(T0 + 2 * MS, [0, bad, 0, 0, 0, 0]), T0 + 2 * MS)
    assert out.twist is None
    assert s.counters["dropped_nonfinite"] == 1
    nxt = s.on_human_twist(tw(T0 + 3 * MS, H * 2), T0 + 3 * MS)
    np.testing.assert_array_equal(nxt.twist.twist, ref.step(H * 2, R).u_con)


def test_out_of_order_human_stamp_is_dropped_and_counted():
    s = primed(mode="passthrough")
    s.on_human_twist(tw(T0 + 10 * MS), T0 + 10 * MS)
    out = s.on_human_twist(tw(T0 + 5 * MS, -H), T0 + 11 * MS)
    assert out.twist is None
    assert s.counters["dropped_out_of_order"] == 1
    assert s.counters["twist_steps"] == 1


def test_out_of_order_robot_stamp_is_dropped():
    s = primed(mode="ocip_robot")
    s.on_robot_twist(tw(T0 - MS, -R), T0 + MS)
    assert s.counters["dropped_out_of_order"] == 1
    out = s.on_human_twist(tw(T0 + 2 * MS), T0 + 2 * MS)
    expected = make_filter("ocip_robot", dof=6).step(H, R)
    np.testing.assert_array_equal(out.twist.twist, expected.u_con)


def test_human_stamp_from_the_future_beyond_the_timeout_is_dropped():
    s = primed(mode="passthrough", human_timeout_s=0.2)
    out = s.on_human_twist(tw(T0 + 500 * MS), T0)
    assert out.twist is None
    assert s.counters["dropped_future_stamp"] == 1


def test_human_twist_older_than_the_timeout_on_arrival_is_dropped():
    s = primed(mode="passthrough", human_timeout_s=0.2)
    out = s.on_human_twist(tw(T0 - 300 * MS), T0)
    assert out.twist is None  # nothing commanded yet: nothing to stop
    assert s.counters["stale_human"] == 1


def test_stale_human_twist_after_motion_stops_with_one_zero():
    s = primed(mode="passthrough", human_timeout_s=0.2)
    s.on_human_twist(tw(T0 + MS), T0 + MS)
    out = s.on_human_twist(tw(T0 + 2 * MS), T0 + 300 * MS)
    np.testing.assert_array_equal(out.twist.twist, np.zeros(6))
    again = s.on_human_twist(tw(T0 + 3 * MS), T0 + 301 * MS)
    assert again.twist is None


# ---------------------------------------------------------------- dead-man


def test_deadman_publishes_the_final_zero_on_three_ticks_then_holds():
    # Issue 18: the final zero goes out on three consecutive ticks (it was one), then silence.
    s = primed(mode="passthrough", human_timeout_s=0.2, robot_timeout_s=5.0, max_output_gap_s=1.0)
    s.on_human_twist(tw(T0 + MS), T0 + MS)
    assert s.tick(T0 + 200 * MS).twist is None  # 199 ms old: still fresh
    stop = s.tick(T0 + 201 * MS)
    np.testing.assert_array_equal(stop.twist.twist, np.zeros(6))
    assert stop.twist.frame_id == FRAME
    assert stop.twist.stamp_ns == T0 + 201 * MS
    for t in (T0 + 211 * MS, T0 + 221 * MS):
        np.testing.assert_array_equal(s.tick(t).twist.twist, np.zeros(6))
    assert s.deadline_ns() is None
    assert s.tick(T0 + 300 * MS) == SessionOutput()
    assert s.counters["deadman_stops"] == 1


def test_deadman_resumes_with_the_next_fresh_human_twist():
    s = primed(mode="passthrough", human_timeout_s=0.2, robot_timeout_s=5.0)
    s.on_human_twist(tw(T0 + MS), T0 + MS)
    s.tick(T0 + 300 * MS)
    out = s.on_human_twist(tw(T0 + 400 * MS), T0 + 400 * MS)
    np.testing.assert_array_equal(out.twist.twist, H)


def test_deadman_reports_its_deadline():
    # The robot twist stays fresh past the dead-man's deadline: the dead-man is due first.
    s = primed(mode="passthrough", human_timeout_s=0.25, robot_timeout_s=5.0, max_output_gap_s=1.0)
    assert s.deadline_ns() is None
    s.on_human_twist(tw(T0 + MS), T0 + 2 * MS)
    assert s.deadline_ns() == T0 + MS + 250 * MS


def test_nothing_is_published_before_any_human_input():
    assert primed().tick(T0 + 10 * S) == SessionOutput()


def test_gripper_deadman_is_independent_of_the_twist():
    s = primed(mode="passthrough", human_timeout_s=0.2, robot_timeout_s=5.0, max_output_gap_s=1.0)
    s.on_robot_gripper(StampedScalar(T0, 0.01), T0)
    s.on_human_gripper(StampedScalar(T0 + MS, 0.02), T0 + MS)
    s.on_human_twist(tw(T0 + 150 * MS), T0 + 150 * MS)
    out = s.tick(T0 + 250 * MS)
    assert out.twist is None
    assert out.gripper == StampedScalar(T0 + 250 * MS, 0.0)


def test_clock_jumping_back_stops_the_arm_and_restarts_on_the_new_timeline():
    s = primed(mode="passthrough")
    s.on_human_twist(tw(T0 + MS), T0 + MS)
    t1 = 5 * S  # e.g. ros2 bag play --loop restarted the recording's clock
    stop = s.on_robot_twist(tw(t1, R), t1)
    np.testing.assert_array_equal(stop.twist.twist, np.zeros(6))
    assert s.counters["clock_jumps"] == 1
    assert s.on_robot_twist(tw(t1 + MS, R), t1 + MS) == SessionOutput()
    out = s.on_human_twist(tw(t1 + 2 * MS), t1 + 2 * MS)
    np.testing.assert_array_equal(out.twist.twist, H)  # not dropped as out of order


def test_clock_jumping_back_while_holding_publishes_nothing():
    s = primed()
    out = s.tick(T0 - S)
    assert out.twist is None
    assert s.counters["clock_jumps"] == 1


# ---------------------------------------------------------------- frames


def test_frame_mismatch_is_refused_with_an_error_and_counted():
    s = primed(mode="passthrough")
    out = s.on_human_twist(tw(T0 + MS, frame="world"), T0 + MS)
    assert out.twist is None
    assert s.counters["frame_refused"] == 1
    assert out.events[0].level == "error"
    assert "'world'" in out.events[0].message


def test_frame_mismatch_errors_are_throttled_to_one_per_second():
    s = primed(mode="passthrough")
    events = []
    for k in range(30):
        t = T0 + k * 50 * MS
        events += s.on_human_twist(tw(t, frame="world"), t).events
    assert s.counters["frame_refused"] == 30
    assert len(events) == 2  # at 0 s and 1.0 s


def test_robot_twist_in_another_frame_is_refused():
    s = session(mode="ocip_robot")
    s.on_robot_twist(tw(T0, R, frame="world"), T0)
    out = s.on_human_twist(tw(T0 + MS), T0 + MS)
    np.testing.assert_array_equal(out.twist.twist, np.zeros(6))  # no robot twist accepted
    assert s.counters["frame_refused"] == 1


def test_empty_input_frame_takes_the_frame_id_parameter():
    s = session(mode="passthrough", frame_id="base")
    s.on_robot_twist(tw(T0, R, frame=""), T0)
    out = s.on_human_twist(tw(T0 + MS, frame=""), T0 + MS)
    assert out.twist.frame_id == "base"
    np.testing.assert_array_equal(out.twist.twist, H)


def test_empty_input_frame_with_empty_parameter_is_refused():
    s = session(mode="passthrough", frame_id="")
    out = s.on_human_twist(tw(T0, frame=""), T0)
    assert out.twist is None
    assert s.counters["frame_refused"] == 1


def test_empty_frame_parameter_takes_the_first_frame_seen():
    s = session(mode="passthrough", frame_id="")
    s.on_robot_twist(tw(T0, R, frame="tool0"), T0)
    assert s.frame_id == "tool0"
    out = s.on_human_twist(tw(T0 + MS, frame="base"), T0 + MS)
    assert out.twist is None
    assert s.counters["frame_refused"] == 1


def test_default_frame_id_filters_an_arm_in_any_frame():
    s = FilterSession(FilterSessionConfig(mode="passthrough"))  # a UR or Kinova arm: base_link
    s.on_robot_twist(tw(T0, R, frame="base_link"), T0)
    out = s.on_human_twist(tw(T0 + MS, H, frame="base_link"), T0 + MS)
    assert out.twist.frame_id == "base_link"
    np.testing.assert_array_equal(out.twist.twist, H)


def test_empty_input_frame_takes_the_first_frame_seen_when_the_parameter_is_empty():
    s = session(mode="passthrough", frame_id="")
    s.on_robot_twist(tw(T0, R, frame="base_link"), T0)
    out = s.on_human_twist(tw(T0 + MS, frame=""), T0 + MS)  # spacenav, teleop_twist_joy
    assert out.twist.frame_id == "base_link"


def test_reset_forgets_the_first_frame_seen():
    s = session(mode="passthrough", frame_id="")
    s.on_robot_twist(tw(T0, R, frame="tool0"), T0)
    s.reset()
    assert s.frame_id == ""


# ---------------------------------------------------------------- limits


def test_clamp_norm_scales_down_keeping_the_direction():
    v = np.array([3.0, 4.0, 0.0])
    np.testing.assert_allclose(clamp_norm(v, 1.0), [0.6, 0.8, 0.0])
    np.testing.assert_array_equal(clamp_norm(v, 5.0), v)
    np.testing.assert_array_equal(clamp_norm(v, 0.0), np.zeros(3))


def test_output_linear_and_angular_velocities_are_clamped_to_their_limits():
    s = primed(mode="passthrough", max_linear=0.05, max_angular=0.1)
    out = s.on_human_twist(tw(T0 + MS, [0.3, 0.4, 0.0, 0.0, 0.0, 1.0]), T0 + MS)
    np.testing.assert_allclose(out.twist.twist, [0.03, 0.04, 0.0, 0.0, 0.0, 0.1])
    assert s.counters["clamped"] == 1


def test_output_gripper_is_clamped_to_max_gripper():
    s = session(mode="passthrough", max_gripper=0.05)
    s.on_robot_gripper(StampedScalar(T0, 0.0), T0)
    out = s.on_human_gripper(StampedScalar(T0 + MS, -0.2), T0 + MS)
    assert out.gripper.value == pytest.approx(-0.05)


# ---------------------------------------------------------------- gripper channel


def test_gripper_is_filtered_with_its_own_previous_step_state():
    s = primed(mode="we")
    ref_g = make_filter("we", dof=1)
    ref_t = make_filter("we", dof=6)
    rng = np.random.default_rng(3)
    t = T0
    for _ in range(20):
        t += MS
        g_r, g_h = rng.normal(0, 0.02, 2)
        s.on_robot_gripper(StampedScalar(t, g_r), t)
        out = s.on_human_gripper(StampedScalar(t, g_h), t)
        assert out.gripper.value == ref_g.step([g_h], [g_r]).u_con[0]
        assert out.debug.labels == ("g",)
        twist = s.on_human_twist(tw(t), t)
        np.testing.assert_array_equal(twist.twist.twist, ref_t.step(H, R).u_con)
        s.on_robot_twist(tw(t, R), t)


def test_missing_robot_gripper_publishes_zero_gripper():
    s = session(mode="passthrough")
    out = s.on_human_gripper(StampedScalar(T0, 0.03), T0)
    assert out.gripper.value == 0.0


def test_non_finite_gripper_is_dropped():
    s = session()
    out = s.on_human_gripper(StampedScalar(T0, math.nan), T0)
    assert out.gripper is None
    assert s.counters["dropped_nonfinite"] == 1


# ---------------------------------------------------------------- configuration and reset


@pytest.mark.parametrize(
    ("name", "value", "match"),
    [
        ("mode", "mig", "one of we, mda"),
        ("m_r", 0.0, "m_r"),
        ("m_r", 1, "expected double"),
        ("human_timeout_s", -1.0, "human_timeout_s"),
        ("output_stamp", "later", "output_stamp"),
        ("nonsense", 1.0, "unknown parameter"),
    ],
)
def test_invalid_configuration_is_refused_with_the_value_named(name, value, match):
    with pytest.raises(WEFilterError, match=match):
        FilterSessionConfig.from_parameters({name: value})


def test_refused_reconfiguration_changes_nothing():
    s = primed(mode="passthrough")
    with pytest.raises(WEFilterError, match="read-only"):
        s.reconfigure(s.config.with_changes({"mode": "mda", "human_input_stamped": False}))
    assert s.config.mode == "passthrough"
    out = s.on_human_twist(tw(T0 + MS), T0 + MS)
    np.testing.assert_array_equal(out.twist.twist, H)


def test_changing_the_mode_resets_the_state():
    s = primed(mode="we")
    s.on_human_twist(tw(T0 + MS), T0 + MS)
    s.reconfigure(s.config.with_changes({"mode": "mda"}))
    s.reconfigure(s.config.with_changes({"mode": "we"}))
    out = s.on_human_twist(tw(T0 + 2 * MS, H * 3), T0 + 2 * MS)
    np.testing.assert_array_equal(out.twist.twist, make_filter("we", dof=6).step(H * 3, R).u_con)


def test_changing_a_limit_keeps_the_filter_state():
    s = primed(mode="we")
    ref = make_filter("we", dof=6)
    s.on_human_twist(tw(T0 + MS), T0 + MS)
    ref.step(H, R)
    s.reconfigure(s.config.with_changes({"max_linear": 2.0}))
    out = s.on_human_twist(tw(T0 + 2 * MS, H * 3), T0 + 2 * MS)
    np.testing.assert_array_equal(out.twist.twist, ref.step(H * 3, R).u_con)


def test_reset_returns_the_previous_step_state_to_zero():
    s = primed(mode="we")
    s.on_human_twist(tw(T0 + MS), T0 + MS)
    s.reset()
    out = s.on_human_twist(tw(T0 + 2 * MS, H * 3), T0 + 2 * MS)
    np.testing.assert_array_equal(out.twist.twist, make_filter("we", dof=6).step(H * 3, R).u_con)


def test_reset_while_moving_keeps_the_deadman_armed():
    s = primed(mode="passthrough", frame_id="", robot_timeout_s=5.0)
    s.on_human_twist(tw(T0 + MS), T0 + MS)
    s.reset()
    stop = s.tick(T0 + S)
    np.testing.assert_array_equal(stop.twist.twist, np.zeros(6))
    assert stop.twist.frame_id == FRAME  # the frame of the command it stops


def test_mode_change_while_moving_keeps_the_deadman_armed():
    s = primed(mode="passthrough", robot_timeout_s=5.0)
    s.on_human_twist(tw(T0 + MS), T0 + MS)
    s.reconfigure(s.config.with_changes({"mode": "we"}))
    assert s.tick(T0 + S).twist is not None


def test_filter_error_publishes_zero_and_is_counted(monkeypatch):
    class Failing:
        def __init__(self, dof):
            self.dof = dof

        def step(self, u_h, u_r, grad=None):
            raise WEFilterError("u_h rejected")

        def reset(self):
            pass

    monkeypatch.setattr("we_filter.session.make_filter", lambda mode, dof, **kw: Failing(dof))
    s = primed(mode="passthrough")
    out = s.on_human_twist(tw(T0 + MS), T0 + MS)
    np.testing.assert_array_equal(out.twist.twist, np.zeros(6))
    assert s.counters["filter_errors"] == 1
    assert "u_h rejected" in out.events[0].message


# ---------------------------------------------------------------- diagnostics


def test_diagnostics_report_the_per_dof_acceptance_over_the_window():
    s = primed(mode="mda", diagnostics_window=2)
    t = T0
    for u_h in (R, -R, R):  # mda accepts the robot's direction, rejects the opposite one
        t += MS
        s.on_human_twist(tw(t, u_h), t)
    report = s.diagnostics(t)
    assert report.window_steps == 2
    assert report.per_dof_acceptance_eq5 == pytest.approx(0.5)
    assert report.mode == "mda"


def test_diagnostics_publish_both_acceptance_metrics_under_their_own_keys():
    s = primed(mode="mda")
    s.on_human_twist(tw(T0 + MS, R), T0 + MS)
    values = dict(s.diagnostics(T0 + MS).key_values())
    assert values["action_acceptance_eq8"] == "1"
    assert values["twist_acceptance_eq8"] == "1"
    assert values["per_dof_acceptance_eq5"] == "1"
    assert [values[f"per_dof_acceptance_eq5_{label}"] for label in TWIST_LABELS] == ["1"] * 6
    assert values["gripper_per_dof_acceptance_eq5"] == "nan"  # no gripper step yet
    assert not any(key.startswith(("acceptance_ratio", "gripper_acceptance")) for key in values)


def test_diagnostics_report_nan_acceptance_before_the_first_step():
    report = primed().diagnostics(T0)
    assert math.isnan(report.action_acceptance_eq8)
    assert math.isnan(report.twist_acceptance_eq8)
    assert math.isnan(report.per_dof_acceptance_eq5)
    assert all(math.isnan(x) for x in report.per_dof_acceptance_eq5_by_dof)


def test_eq8_rejects_idle_steps_that_eq5_accepts():
    s = primed(mode="passthrough")
    t = T0
    for u_h in (H, np.zeros(6), H, np.zeros(6)):  # passthrough flags every DOF accepted
        t += MS
        s.on_human_twist(tw(t, u_h), t)
    report = s.diagnostics(t)
    assert report.per_dof_acceptance_eq5 == 1.0
    assert report.action_acceptance_eq8 == 0.5  # u_H = 0: u_H·u_con = 0 is not > 0


def test_eq8_rejects_the_mda_zero_fallback_as_eq5_does():
    s = primed(mode="mda", diagnostics_window=3)
    t = T0
    for u_h in (R, -R, -R, R):  # -R: rejected, u_con = 0
        t += MS
        out = s.on_human_twist(tw(t, u_h), t)
    report = s.diagnostics(t)
    np.testing.assert_array_equal(out.twist.twist, R)
    assert report.action_acceptance_eq8 == pytest.approx(1 / 3)
    assert report.per_dof_acceptance_eq5 == pytest.approx(1 / 3)


def test_eq8_accepts_a_we_step_whose_replaced_dof_keeps_the_human_sign():
    # From rest (h0 = r0 = c0 = 0) Eq. 5 accepts a DOF iff |h - r| < e_b * tol = 0.01.
    u_r = H.copy()
    u_r[0] = 0.05  # vx: |0.1 - 0.05| >= 0.01, rejected; Eq. 6 gives c = 0.09, same sign as h
    s = session(mode="we")
    s.on_robot_twist(tw(T0, u_r), T0)
    out = s.on_human_twist(tw(T0 + MS, H), T0 + MS)
    report = s.diagnostics(T0 + MS)
    np.testing.assert_array_equal(out.debug.accepted, [False] + [True] * 5)
    assert out.twist.twist[0] == pytest.approx(0.09)
    assert report.per_dof_acceptance_eq5 == pytest.approx(5 / 6)
    assert report.per_dof_acceptance_eq5_by_dof == pytest.approx((0.0,) + (1.0,) * 5)
    assert report.action_acceptance_eq8 == 1.0


def test_eq8_of_a_twist_step_adds_the_latest_gripper_step():
    s = primed(mode="passthrough")
    s.on_robot_gripper(StampedScalar(T0, 0.0), T0)
    s.on_human_gripper(StampedScalar(T0 + MS, 0.05), T0 + MS)  # g_H * g_con = 0.0025
    s.on_human_twist(tw(T0 + 2 * MS, np.zeros(6)), T0 + 2 * MS)  # twist idle
    assert s.diagnostics(T0 + 2 * MS).action_acceptance_eq8 == 1.0


def test_twist_eq8_rejects_a_stopped_twist_that_the_whole_actions_product_accepts():
    s = primed(mode="mda")
    s.on_robot_gripper(StampedScalar(T0, 0.05), T0)
    s.on_human_gripper(StampedScalar(T0 + MS, 0.05), T0 + MS)  # accepted: g_con = g_H
    out = s.on_human_twist(tw(T0 + 2 * MS, -R), T0 + 2 * MS)  # rejected: u_con = 0
    report = s.diagnostics(T0 + 2 * MS)
    np.testing.assert_array_equal(out.twist.twist, np.zeros(6))
    assert report.action_acceptance_eq8 == 1.0  # u_H·u_con = 0 + 0.05 * 0.05
    assert report.twist_acceptance_eq8 == 0.0
    assert report.per_dof_acceptance_eq5 == 0.0


def test_eq8_of_a_twist_step_takes_no_gripper_values_while_the_gripper_holds():
    s = primed(mode="passthrough", robot_timeout_s=5.0)
    s.on_robot_gripper(StampedScalar(T0, 0.0), T0)
    s.on_human_gripper(StampedScalar(T0 + MS, 0.05), T0 + MS)
    s.tick(T0 + S)  # both channels' dead-man: the gripper holds
    s.on_human_twist(tw(T0 + S + MS, np.zeros(6)), T0 + S + MS)
    report = s.diagnostics(T0 + S + MS)
    assert report.holding_gripper
    assert report.action_acceptance_eq8 == 0.0


def test_eq8_of_a_twist_step_forgets_the_gripper_values_on_reset():
    s = primed(mode="passthrough")
    s.on_robot_gripper(StampedScalar(T0, 0.0), T0)
    s.on_human_gripper(StampedScalar(T0 + MS, 0.05), T0 + MS)
    s.reset()
    s.on_human_twist(tw(T0 + 2 * MS, np.zeros(6)), T0 + 2 * MS)
    assert s.diagnostics(T0 + 2 * MS).action_acceptance_eq8 == 0.0


def test_eq8_and_eq5_cover_the_same_window_after_a_reset_and_a_new_window_length():
    s = primed(mode="passthrough")
    t = T0
    for u_h in (H, H, np.zeros(6)):
        t += MS
        s.on_human_twist(tw(t, u_h), t)
    s.reset()
    for u_h in (np.zeros(6), H, H):
        t += MS
        s.on_human_twist(tw(t, u_h), t)
    assert s.diagnostics(t).action_acceptance_eq8 == pytest.approx(2 / 3)
    s.reconfigure(s.config.with_changes({"diagnostics_window": 2}))
    report = s.diagnostics(t)
    assert (report.window_steps, report.action_acceptance_eq8) == (2, 1.0)


def test_diagnostics_count_drops_and_report_them_since_the_last_report():
    s = primed()
    s.on_human_twist(tw(T0 + MS, [math.nan] * 6), T0 + MS)
    first = s.diagnostics(T0 + S)
    second = s.diagnostics(T0 + 2 * S)
    assert first.counters["dropped_nonfinite"] == 1
    assert first.new_counts["dropped_nonfinite"] == 1
    assert second.new_counts["dropped_nonfinite"] == 0
    assert first.level == 1


def test_diagnostics_are_ok_while_the_deadman_holds():
    # Issue 18: an operator who lets go is the normal idle case, not a warning.
    s = primed(mode="passthrough", robot_timeout_s=5.0)
    s.on_human_twist(tw(T0 + MS), T0 + MS)
    s.tick(T0 + S)
    report = s.diagnostics(T0 + S)
    assert report.level == 0
    assert "dead-man" in report.message
    assert ("holding_twist", "true") in report.key_values()
    assert ("output_state_twist", "STOPPED") in report.key_values()


def test_diagnostics_error_after_frame_refusals():
    s = primed()
    s.on_human_twist(tw(T0 + MS, frame="world"), T0 + MS)
    assert s.diagnostics(T0 + S).level == 2


def burst(s: FilterSession, t: int = T0) -> tuple[int, SessionOutput]:
    """u_H 0.1 -> 1.0 against u_R = 0.1 on every twist DOF (the burst of we_filter.numeric): in
    mode we_numeric one failed solve per DOF, returning x0 = u_R and violating |e_c| <= e_b."""
    outputs = []
    for h in (0.1, 1.0):
        t += 33 * MS
        s.on_robot_twist(tw(t, np.full(6, 0.1)), t)
        outputs.append(s.on_human_twist(tw(t, np.full(6, h)), t))
    return t, outputs[-1]


@pytest.mark.parametrize("mode", ["we", "mda", "passthrough"])
def test_other_modes_report_no_numeric_solver_counts(mode):
    s = session(mode=mode, tolerance=0.01)
    t, out = burst(s)
    report = s.diagnostics(t)
    assert s.solver_stats() is None
    assert report.solver is None
    assert not any(key.startswith("numeric") for key, _ in report.key_values())
    assert out.solver is None


def test_numeric_solver_flags_of_a_twist_step_are_the_filters_result():
    t, out = burst(session(mode="we_numeric", tolerance=0.01))
    assert out.solver.labels == TWIST_LABELS
    assert out.solver.stamp_ns == out.debug.stamp_ns == t
    assert out.solver.solved.all()
    assert out.solver.returned_x0.all()
    assert out.solver.violated.all()
    assert not out.solver.converged.any()
    assert out.solver.status.tolist() == [4] * 6  # SLSQP: inequality constraints incompatible


def test_numeric_solver_counts_are_kept_over_a_reset_and_a_parameter_change():
    s = session(mode="we_numeric", tolerance=0.01)
    t, _ = burst(s)
    s.reset()
    s.reconfigure(s.config.with_changes({"tolerance": 0.02}))  # rebuilds the filters
    t, _ = burst(s, t + S)
    assert dict(s.diagnostics(t).key_values())["numeric_solved"] == "12"
    assert (s.solver_stats().returned_x0, s.solver_stats().converged) == (12, 0)


# ---------------------------------------------------------------- robustness


_values = st.one_of(st.floats(-2.0, 2.0), st.sampled_from([math.nan, math.inf, -math.inf, 0.0]))
_event = st.tuples(
    st.sampled_from(["human_twist", "robot_twist", "human_gripper", "robot_gripper", "tick"]),
    st.integers(-50 * MS, 400 * MS),  # stamp offset from the clock
    st.integers(0, 150 * MS),  # clock advance
    st.lists(_values, min_size=6, max_size=6),
    st.sampled_from([FRAME, "", "world"]),
)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(_event, max_size=60),
    st.sampled_from(["we", "mda", "ocip_robot", "passthrough"]),
    st.sampled_from([LIMITER_OFF, {"max_linear_accel": A_LIN, "max_angular_accel": A_ANG}]),
)
def test_any_input_sequence_never_raises_and_publishes_only_finite_commands_within_limits(
    events, mode, limiter
):
    s = session(mode=mode, max_linear=0.3, max_angular=0.5, max_gripper=0.05, **limiter)
    now = T0
    for kind, offset, advance, values, frame in events:
        now += advance
        stamp = now - offset
        if kind == "tick":
            out = s.tick(now)
        elif kind.endswith("twist"):
            out = s.handle(kind, StampedTwist(stamp, frame, np.array(values)), now)
        else:
            out = s.handle(kind, StampedScalar(now, values[0]), now)
        if out.twist is not None:
            v = out.twist.twist
            assert np.isfinite(v).all()
            assert np.linalg.norm(v[:3]) <= 0.3 + 1e-12
            assert np.linalg.norm(v[3:]) <= 0.5 + 1e-12
            assert out.twist.frame_id == FRAME
        if out.gripper is not None:
            assert abs(out.gripper.value) <= 0.05 + 1e-12


# ---------------------------------------------------------------- output limiter (default on)


def defaults(**params) -> FilterSession:
    """A session with the node's defaults (limiter on, frame_id empty) and a fresh robot twist."""
    s = FilterSession(FilterSessionConfig.from_parameters(params))
    s.on_robot_twist(tw(T0, R), T0)
    return s


def assert_rate_bounded(outputs, a_lin=A_LIN, a_ang=A_ANG, *, start=None):
    """Each (now_ns, twist) differs from the previous by <= a·dt; before the first comes
    ``start`` (``(now_ns, twist)``, default: rest, as before any command)."""
    prev_t, prev = (None, np.zeros(6)) if start is None else start
    for t, twist in outputs:
        dt = MAX_STEP_S if prev_t is None else min(max(t - prev_t, 0) / S, MAX_STEP_S)
        step = twist - prev
        assert vector_norm(step[:3]) <= a_lin * dt * (1 + 1e-12), (t, twist, prev)
        assert vector_norm(step[3:]) <= a_ang * dt * (1 + 1e-12), (t, twist, prev)
        prev_t, prev = t, twist


def run_out(s: FilterSession, start_ns: int) -> list[tuple[int, np.ndarray]]:
    """Tick every WATCHDOG_PERIOD_S from start_ns, as the node does, until nothing is left."""
    out, t = [], start_ns
    while (deadline := s.deadline_ns()) is not None and len(out) < 1000:
        t = max(t + WATCHDOG_NS, deadline) if deadline > t else t + WATCHDOG_NS
        res = s.tick(t)
        if res.twist is not None:
            out.append((t, res.twist.twist))
    return out


def up_to_speed(s: FilterSession, start_ns: int = T0) -> list[tuple[int, np.ndarray]]:
    """FAST every 50 ms from start_ns until the limited output reaches it (four steps)."""
    outputs = []
    for k in range(10):
        t = start_ns + k * 50 * MS
        outputs.append((t, s.on_human_twist(tw(t, FAST), t).twist.twist))
        if np.array_equal(outputs[-1][1], FAST):
            return outputs
    raise AssertionError(f"never reached full speed: {outputs}")


def test_defaults_turn_the_limiter_on_and_take_the_first_frame_seen():
    cfg = FilterSessionConfig()
    assert (cfg.max_linear_accel, cfg.max_angular_accel, cfg.frame_id) == (A_LIN, A_ANG, "")
    assert cfg.stop_ramp_bound_s == pytest.approx(0.1)  # 0.5 m/s at 5 m/s², 1 rad/s at 10


def test_default_limiter_ramps_a_step_of_the_filter_output():
    s = defaults(mode="passthrough", robot_timeout_s=5.0)
    outputs = []
    for k in range(8):
        t = T0 + k * 33 * MS
        outputs.append((t, s.on_human_twist(tw(t, FAST), t).twist.twist))
    assert_rate_bounded(outputs)
    np.testing.assert_allclose(outputs[0][1], FAST * MAX_STEP_S / 0.1)  # from rest, 50 ms
    np.testing.assert_array_equal(outputs[-1][1], FAST)
    assert s.counters["rate_limited"] == 3  # a/30 (from rest), then a·33 ms twice, then FAST


def test_mdas_zero_fallback_is_ramped_down_not_stepped():
    s = defaults(mode="mda")
    robot = np.array([0.4, 0.0, 0.0, 0.0, 0.0, 0.0])
    t = T0
    for _ in range(5):  # along the robot: accepted, up to 0.4 m/s
        t += 33 * MS
        s.on_robot_twist(tw(t, robot), t)
        s.on_human_twist(tw(t, robot), t)
    t += 33 * MS
    s.on_robot_twist(tw(t, robot), t)
    out = s.on_human_twist(tw(t, -robot), t)  # against the robot: MDA's output is zero
    assert out.twist.twist[0] == pytest.approx(0.4 - A_LIN * 0.033)


def every_tick(s: FilterSession, start_ns: int, until_ns: int) -> list[tuple[int, np.ndarray]]:
    """Tick every WATCHDOG_PERIOD_S from start_ns (the node's timer, whatever its phase) up to
    until_ns; the twists published, with their times."""
    out = []
    for t in range(start_ns, until_ns + 1, WATCHDOG_NS):
        res = s.tick(t)
        if res.twist is not None:
            out.append((t, res.twist.twist))
    return out


RAMP_NS = round(0.1 * S)  # the stop ramp from FAST at the default limits


def test_deadman_stop_ramps_down_before_the_deadline_then_holds():
    s = defaults(mode="passthrough", robot_timeout_s=5.0, max_output_gap_s=1.0)
    motion = up_to_speed(s)
    t_h = motion[-1][0]
    deadline = t_h + 200 * MS  # human_time + human_timeout_s
    begin = deadline - RAMP_NS - WATCHDOG_NS
    assert s.deadline_ns() == begin  # the replay ticks there
    stop = run_out(s, t_h)
    assert stop[0][0] == begin
    norms = [vector_norm(v[:3]) for _, v in stop]
    assert norms == sorted(norms, reverse=True)
    assert all(v.any() for _, v in stop[:-3])
    # Issue 18: exactly zero on three consecutive ticks (it was once).
    assert all(not v.any() for _, v in stop[-3:])
    assert [t - stop[-3][0] for t, _ in stop[-3:]] == [0, WATCHDOG_NS, 2 * WATCHDOG_NS]
    assert stop[-3][0] <= deadline
    assert_rate_bounded(motion + stop)
    assert s.counters["anticipated_stops"] == 1
    assert s.counters["deadman_stops"] == 1  # committed by run_out's tick at the deadline
    assert s.deadline_ns() is None  # holding
    assert s.tick(stop[-1][0] + S) == SessionOutput()


@pytest.mark.parametrize("phase_ms", [0.0, 1.0, 5.0, 9.999])
def test_at_the_nodes_ticks_the_deadman_ramp_is_zero_by_the_deadline_and_commits_there(phase_ms):
    s = defaults(mode="passthrough", robot_timeout_s=5.0, max_output_gap_s=1.0)
    motion = up_to_speed(s)
    t_h = motion[-1][0]
    deadline = t_h + 200 * MS
    first_tick = t_h + round(phase_ms * MS)
    last_before = first_tick + (deadline - 1 - first_tick) // WATCHDOG_NS * WATCHDOG_NS
    before = every_tick(s, first_tick, last_before)
    assert s.counters["deadman_stops"] == 0  # the input has not timed out yet
    assert len(before) >= 3
    first_zero = next(k for k, (_, v) in enumerate(before) if not v.any())
    assert all(v.any() for _, v in before[:first_zero])
    assert_rate_bounded(motion + before)
    after = every_tick(s, last_before + WATCHDOG_NS, deadline + S)
    # Issue 18: the zero goes out on three consecutive ticks in all (it was once); the dead-man
    # commits at the deadline without a stop of its own.
    zeros = before[first_zero:] + after
    assert len(zeros) == 3
    assert all(not v.any() for _, v in zeros)
    assert [t - zeros[0][0] for t, _ in zeros] == [0, WATCHDOG_NS, 2 * WATCHDOG_NS]
    assert s.counters["deadman_stops"] == 1
    assert s.diagnostics(deadline + S).holding_twist


def test_a_stop_never_publishes_a_non_zero_command_after_its_deadline():
    s = defaults(mode="passthrough", robot_timeout_s=5.0)
    t_h = up_to_speed(s)[-1][0]
    deadline = t_h + 200 * MS
    first = s.tick(deadline - RAMP_NS - WATCHDOG_NS)  # the early stop begins
    assert first.twist.twist.any()
    late = s.tick(deadline)  # the executor stalled until the deadline
    np.testing.assert_array_equal(late.twist.twist, np.zeros(6))
    assert s.counters["deadman_stops"] == 1
    final = run_out(s, deadline)  # Issue 18: two more zeros on the next ticks, then nothing
    assert [t for t, _ in final] == [deadline + WATCHDOG_NS, deadline + 2 * WATCHDOG_NS]
    assert all(not v.any() for _, v in final)
    assert s.deadline_ns() is None


def test_robot_deadline_ends_the_ramp_before_the_planner_input_is_stale():
    s = defaults(mode="passthrough", robot_timeout_s=0.5, human_timeout_s=1.0)
    deadline = T0 + 500 * MS  # the only robot twist, at T0, plus robot_timeout_s
    humans = [T0 + 5 * MS + k * 33 * MS for k in range(20)]  # up to 632 ms
    ticks = range(T0 + WATCHDOG_NS, T0 + 700 * MS, WATCHDOG_NS)
    outputs = []
    for t, kind in sorted([(t, "human") for t in humans] + [(t, "tick") for t in ticks]):
        res = s.on_human_twist(tw(t, FAST), t) if kind == "human" else s.tick(t)
        if res.twist is not None:
            outputs.append((t, res.twist.twist))
    assert_rate_bounded(outputs)
    assert all(not v.any() for t, v in outputs if t >= deadline)
    zero = next(k for k, (_, v) in enumerate(outputs) if not v.any())
    assert outputs[zero][0] < deadline
    begin = next(k for k, (t, _) in enumerate(outputs) if t >= deadline - RAMP_NS - WATCHDOG_NS)
    np.testing.assert_array_equal(outputs[begin - 1][1], FAST)
    norms = [vector_norm(v[:3]) for _, v in outputs[begin:]]
    assert norms == sorted(norms, reverse=True)  # human steps go on with the ramp, then zeros
    assert s.counters["anticipated_stops"] == 1
    assert s.counters["stale_robot"] == sum(t >= deadline for t in humans)


def test_a_human_step_that_could_not_stop_by_the_deadline_ramps_down_instead():
    s = defaults(mode="passthrough", robot_timeout_s=0.2, human_timeout_s=1.0)
    deadline = T0 + 200 * MS  # the only robot twist, at T0
    outputs = {}
    for k in range(4):  # from rest towards FAST: 0.167, 0.332, 0.497 m/s, then 0.5 due at 104 ms
        t = T0 + 5 * MS + k * 33 * MS
        outputs[t] = s.on_human_twist(tw(t, FAST), t)
    accelerated, blocked = outputs[T0 + 71 * MS], outputs[T0 + 104 * MS]
    # FAST at 104 ms would need 100 ms + a tick to stop: later than 200 ms. The step ramps down.
    assert blocked.debug is None
    assert vector_norm(blocked.twist.twist[:3]) < vector_norm(accelerated.twist.twist[:3])
    assert s.counters["anticipated_stops"] == 1
    tail = every_tick(s, T0 + 110 * MS, T0 + 300 * MS)
    ramp = [(t, o.twist.twist) for t, o in outputs.items()] + tail
    assert_rate_bounded(ramp)
    assert all(not v.any() for t, v in ramp if t >= deadline)
    assert not tail[-1][1].any()


def test_a_fresh_human_input_during_the_early_stop_resumes_filtering():
    s = defaults(mode="passthrough", robot_timeout_s=5.0)
    t_h = up_to_speed(s)[-1][0]
    begin = t_h + 200 * MS - RAMP_NS - WATCHDOG_NS
    ramp = [(t, s.tick(t).twist.twist) for t in (begin, begin + WATCHDOG_NS)]
    t = begin + 15 * MS
    resumed = s.on_human_twist(tw(t, FAST), t)
    assert resumed.debug is not None  # a real filter step
    last = ramp[-1][1]
    assert vector_norm(resumed.twist.twist[:3]) > vector_norm(last[:3])  # ramping up again
    assert_rate_bounded([(t, resumed.twist.twist)], start=ramp[-1])
    # The old deadline means nothing now: no dead-man, no hold (the watchdog caught up towards
    # FAST meanwhile, and ramps for the new input's deadline in time).
    s.tick(t_h + 200 * MS)
    assert not s.diagnostics(t_h + 200 * MS).holding_twist
    assert s.counters["anticipated_stops"] == 2  # the resumed one, and one for the new deadline
    assert s.counters["deadman_stops"] == 0


def test_a_fresh_human_input_after_the_early_stops_zero_resumes_without_a_deadman_stop():
    s = defaults(mode="passthrough", robot_timeout_s=5.0)
    t_h = up_to_speed(s)[-1][0]
    stop = every_tick(s, t_h + 2 * MS, t_h + 195 * MS)
    np.testing.assert_array_equal(stop[-1][1], np.zeros(6))
    t = t_h + 196 * MS
    out = s.on_human_twist(tw(t, FAST), t)
    assert out.twist.twist.any()
    assert s.counters["deadman_stops"] == 0
    assert not s.diagnostics(t).holding_twist


def test_a_fresh_robot_input_during_the_early_stop_resumes_from_the_ramp():
    s = defaults(mode="passthrough", robot_timeout_s=0.3, human_timeout_s=1.0)
    t_h = up_to_speed(s)[-1][0]  # FAST from T0 + 150 ms; the robot twist is from T0
    begin = T0 + 300 * MS - RAMP_NS - WATCHDOG_NS
    assert s.deadline_ns() == begin
    ramp = [(t, s.tick(t).twist.twist) for t in range(begin, begin + 3 * WATCHDOG_NS, WATCHDOG_NS)]
    held = s.on_human_twist(tw(t_h + 50 * MS, FAST), begin + 25 * MS)  # the robot is still due
    assert held.debug is None
    assert vector_norm(held.twist.twist[:3]) < vector_norm(ramp[-1][1][:3])
    t = begin + 30 * MS
    s.on_robot_twist(tw(t, R), t)
    resumed = s.on_human_twist(tw(t + MS, FAST), t + MS).twist.twist
    assert_rate_bounded([(t + MS, resumed)], start=(begin + 25 * MS, held.twist.twist))
    assert vector_norm(resumed[:3]) > vector_norm(held.twist.twist[:3])
    assert s.counters["stale_robot"] == 0


def test_stale_robot_stop_after_a_stalled_watchdog_ramps_and_the_next_fresh_step_continues():
    s = defaults(mode="passthrough", robot_timeout_s=0.3, human_timeout_s=1.0)
    t = T0
    for k in range(4):  # up to FAST, with the robot twist refreshed at each step
        t = T0 + k * 40 * MS
        s.on_robot_twist(tw(t, R), t)
        s.on_human_twist(tw(t, FAST), t)
    t += 320 * MS  # no tick ran (a stalled watchdog): the robot twist is stale
    first = s.on_human_twist(tw(t, FAST), t)
    assert 0.0 < vector_norm(first.twist.twist[:3]) < 0.5  # the ramp starts at this step
    assert s.counters["stale_robot"] == 1
    ramp = [(t, first.twist.twist)]
    for k in (1, 2, 3):
        ramp.append((t + k * WATCHDOG_NS, s.tick(t + k * WATCHDOG_NS).twist.twist))
    assert_rate_bounded(ramp[1:], start=ramp[0])
    assert ramp[-1][1].any()
    t_r, last = ramp[-1]
    s.on_robot_twist(tw(t_r + MS, R), t_r + MS)
    resumed = s.on_human_twist(tw(t_r + 2 * MS, FAST), t_r + 2 * MS).twist.twist
    assert vector_norm(resumed[:3] - last[:3]) <= A_LIN * 0.002 * (1 + 1e-12)


def test_stale_human_after_motion_and_a_stalled_watchdog_ramps_like_the_deadman():
    s = defaults(mode="passthrough", robot_timeout_s=5.0)
    t = up_to_speed(s)[-1][0]
    out = s.on_human_twist(tw(t + 10 * MS), t + 300 * MS)  # 290 ms old on arrival, no tick ran
    assert 0.0 < out.twist.twist[0] < 0.5  # the ramp starts at this step
    stop = run_out(s, t + 300 * MS)
    np.testing.assert_array_equal(stop[-1][1], np.zeros(6))
    assert s.counters["deadman_stops"] == 1
    assert s.deadline_ns() is None


def test_limiter_off_stops_with_one_zero_at_the_deadline_and_never_early():
    # Issue 18: that zero goes out on three consecutive ticks (it was once).
    s = defaults(mode="passthrough", robot_timeout_s=5.0, max_output_gap_s=1.0, **LIMITER_OFF)
    t_h = T0 + 40 * MS
    s.on_human_twist(tw(t_h, FAST), t_h)
    assert s.deadline_ns() == t_h + 200 * MS
    assert every_tick(s, t_h + 5 * MS, t_h + 195 * MS) == []
    stop = every_tick(s, t_h + 200 * MS, t_h + S)
    assert [t - t_h for t, _ in stop] == [200 * MS, 210 * MS, 220 * MS]
    assert all(not v.any() for _, v in stop)
    assert s.counters["anticipated_stops"] == 0


def test_filter_error_stop_ramps_down(monkeypatch):
    calls = [0]

    class FailsLater:
        def __init__(self, dof):
            self.dof = dof

        def step(self, u_h, u_r, grad=None):
            calls[0] += 1
            if calls[0] > 4:
                raise WEFilterError("u_h rejected")
            return make_filter("passthrough", dof=self.dof).step(u_h, u_r)

        def reset(self):
            pass

    monkeypatch.setattr("we_filter.session.make_filter", lambda mode, dof, **kw: FailsLater(dof))
    s = defaults(mode="passthrough", robot_timeout_s=5.0)
    outputs = up_to_speed(s)
    t = outputs[-1][0] + 50 * MS
    outputs.append((t, s.on_human_twist(tw(t, FAST), t).twist.twist))
    assert s.counters["filter_errors"] == 1
    outputs += run_out(s, t)
    assert_rate_bounded(outputs)
    np.testing.assert_array_equal(outputs[-1][1], np.zeros(6))


def test_clock_jump_back_ramps_down_on_the_new_timeline():
    s = defaults(mode="passthrough", robot_timeout_s=5.0)
    up_to_speed(s)
    t1 = 5 * S
    first = s.on_robot_twist(tw(t1, R), t1)
    np.testing.assert_array_equal(first.twist.twist, FAST)  # no time has passed on the new clock
    stop = run_out(s, t1)
    assert_rate_bounded(stop, start=(t1, FAST))
    np.testing.assert_array_equal(stop[-1][1], np.zeros(6))
    assert s.counters["clock_jumps"] == 1


def test_lowering_a_speed_limit_wins_over_the_rate_limit():
    s = defaults(mode="passthrough", robot_timeout_s=5.0)
    t = up_to_speed(s)[-1][0] + 10 * MS
    s.reconfigure(s.config.with_changes({"max_linear": 0.1}))
    out = s.on_human_twist(tw(t, FAST), t)
    assert vector_norm(out.twist.twist[:3]) <= 0.1


def test_a_speed_limit_whose_stop_would_take_too_long_is_refused():
    with pytest.raises(WEFilterError, match=r"max_linear_accel to at least 13.33"):
        FilterSessionConfig(max_linear=2.0)
    assert FilterSessionConfig(max_linear=2.0, max_linear_accel=0.0).max_linear == 2.0
    with pytest.raises(WEFilterError, match="max_angular_accel"):
        FilterSessionConfig().with_changes({"max_angular_accel": 1.0})


@settings(max_examples=80, deadline=None)
@given(
    speeds=st.lists(st.tuples(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0)), min_size=1,
                    max_size=6),
    gaps=st.lists(st.integers(5 * MS, 60 * MS), min_size=6, max_size=6),
    a_lin=st.floats(10 / 3, 26.0),  # issue 18: at most twice the Panda's 13 m/s^2
    a_ang=st.floats(20 / 3, 50.0),
    timeout_ms=st.integers(10, 500),
)  # fmt: skip
def test_any_motion_stops_within_the_bound_and_never_with_a_forbidden_step(
    speeds, gaps, a_lin, a_ang, timeout_ms
):
    s = defaults(mode="passthrough", robot_timeout_s=10.0, human_timeout_s=timeout_ms / 1e3,
                 max_linear_accel=a_lin, max_angular_accel=a_ang)  # fmt: skip
    cfg = s.config
    outputs, t, t_h = [], T0, None
    for (lin, ang), gap in zip(speeds, gaps, strict=False):
        t += gap
        out = s.on_human_twist(tw(t, [lin * 0.3, -lin * 0.4, 0.0, ang, 0.0, 0.0]), t)
        for res in (out, s.tick(t + 1)):
            if res.twist is not None:
                outputs.append((t if res is out else t + 1, res.twist.twist))
        t += 1
        t_h = t - 1  # every input is fresh (stamped on arrival, in order)
    tail = run_out(s, t)
    assert_rate_bounded(outputs + tail, a_lin, a_ang)
    assert not tail or not tail[-1][1].any()
    if t_h is not None:
        deadline = t_h + round(cfg.human_timeout_s * S)
        assert all(not v.any() for tt, v in outputs + tail if tt >= deadline)


_input = st.tuples(
    st.sampled_from(["human", "robot", "both"]),
    st.integers(1 * MS, 150 * MS),  # time since the previous input
    st.floats(-1.0, 1.0),
    st.floats(-1.0, 1.0),
)


@settings(max_examples=150, deadline=None)
@given(
    inputs=st.lists(_input, min_size=1, max_size=25),
    a_lin=st.floats(10 / 3, 26.0),  # issue 18: at most twice the Panda's 13 m/s^2
    a_ang=st.floats(20 / 3, 50.0),
    human_ms=st.integers(10, 500),
    robot_ms=st.integers(10, 500),
    phase=st.integers(0, WATCHDOG_NS - 1),
)  # fmt: skip
def test_no_non_zero_command_outlives_the_human_or_the_robot_deadline(
    inputs, a_lin, a_ang, human_ms, robot_ms, phase
):
    s = FilterSession(FilterSessionConfig.from_parameters({
        "mode": "passthrough", "human_timeout_s": human_ms / 1e3, "robot_timeout_s": robot_ms / 1e3,
        "max_linear_accel": a_lin, "max_angular_accel": a_ang}))  # fmt: skip
    events, t = [], T0
    for kind, gap, lin, ang in inputs:
        t += gap
        events.append((t, kind, [lin * 0.4, -lin * 0.3, 0.1 * lin, ang, -0.5 * ang, 0.0]))
    end = t + S
    events += [(tick, "tick", None) for tick in range(T0 + phase, end, WATCHDOG_NS)]
    outputs, last = [], {"human": None, "robot": None}
    for t, kind, vec in sorted(events, key=lambda e: (e[0], e[1] == "tick")):
        if kind in ("robot", "both"):
            s.on_robot_twist(tw(t, R), t)
            last["robot"] = t
        if kind in ("human", "both"):
            last["human"] = t
            res = s.on_human_twist(tw(t, vec), t)
        elif kind == "tick":
            res = s.tick(t)
        else:
            continue
        if res.twist is not None:
            outputs.append((t, res.twist.twist))
            if res.twist.twist.any():  # a fresh human and robot input, due after this output
                assert last["human"] is not None
                assert last["robot"] is not None
                assert t < last["human"] + human_ms * MS
                assert t < last["robot"] + robot_ms * MS
    assert_rate_bounded(outputs, a_lin, a_ang)
    assert not outputs or not outputs[-1][1].any()


# ---------------------------------------------------------------- extreme values

_huge = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False),
    st.sampled_from([1e308, -1e308, 1.7976931348623157e308, 5e-324, -5e-324, 3.37e307]),
)


@settings(max_examples=150, deadline=None)
@given(
    steps=st.lists(st.tuples(st.lists(_huge, min_size=6, max_size=6),
                             st.lists(_huge, min_size=6, max_size=6)), min_size=1, max_size=5),
    mode=st.sampled_from(["we", "mda", "ocip_robot", "passthrough"]),
    limiter=st.booleans(),
    tiny=st.booleans(),
)  # fmt: skip
def test_extreme_inputs_give_bounded_commands_finite_debug_and_no_warnings(
    steps, mode, limiter, tiny
):
    limits = {"max_linear": 1e-16, "max_angular": 1e-16} if tiny else {}
    params = {"mode": mode, **limits, **({} if limiter else LIMITER_OFF)}
    s = FilterSession(FilterSessionConfig.from_parameters(params))
    cfg, t = s.config, T0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for h, r in steps:
            t += 33 * MS
            s.on_robot_twist(tw(t, r), t)
            out = s.on_human_twist(tw(t, h), t)
            v = out.twist.twist
            assert np.isfinite(v).all()
            assert vector_norm(v[:3]) <= cfg.max_linear
            assert vector_norm(v[3:]) <= cfg.max_angular
            if out.debug is not None:
                assert all(np.isfinite(x).all() for x in (out.debug.e_r, out.debug.e_c,
                                                          out.debug.effort))  # fmt: skip
        run_out(s, t)


def test_debug_beyond_the_float_range_is_saturated_counted_and_logged():
    s = session(mode="we")
    huge = np.array([1e308, -1e308, 1e308, 1.7e308, 1e308, 1.7e308])
    s.on_robot_twist(tw(T0, -huge), T0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = s.on_human_twist(tw(T0 + MS, huge), T0 + MS)
    assert np.isfinite(out.debug.data()).all()
    assert out.debug.effort.min() == -np.finfo(np.float64).max
    assert s.counters["debug_saturated"] == 1
    assert out.events[0].level == "warn"
    assert "saturated" in out.events[0].message


def test_the_watchdog_catches_up_to_an_output_the_limiter_held_back():
    s = defaults(mode="passthrough", robot_timeout_s=5.0)
    t_h = up_to_speed(s)[-1][0]
    t = t_h + 5 * MS
    held = s.on_human_twist(tw(t, np.zeros(6)), t).twist.twist  # the operator lets go
    assert held.any()  # one step of a·dt only
    ticks = every_tick(s, t + 1 * MS, t + 150 * MS)
    commands = [v for _, v in ticks]
    assert_rate_bounded(ticks, start=(t, held))
    np.testing.assert_array_equal(commands[-1], np.zeros(6))  # zero long before the dead-man
    first_zero = next(k for k, (_, v) in enumerate(ticks) if not v.any())
    assert ticks[first_zero][0] - t <= RAMP_NS + 2 * WATCHDOG_NS
    assert s.counters["deadman_stops"] == 0


# ---------------------------------------------------------------- continuous output (issue 18)

GAP_NS = 50 * MS  # the default max_output_gap_s


def test_a_silent_operator_gets_the_command_repeated_until_the_final_zero_then_silence():
    s = defaults(mode="passthrough", robot_timeout_s=5.0)
    motion = up_to_speed(s)
    t_h = motion[-1][0]
    ticks = every_tick(s, t_h + WATCHDOG_NS, t_h + S)
    stream = [motion[-1], *ticks]
    first_zero = next(k for k, (_, v) in enumerate(stream) if not v.any())
    gaps = [b[0] - a[0] for a, b in itertools.pairwise(stream[: first_zero + 1])]
    assert max(gaps) <= GAP_NS
    repeats = [(t, v) for t, v in stream[1:first_zero] if np.array_equal(v, FAST)]
    assert [t - t_h for t, _ in repeats] == [GAP_NS]  # once, before the early stop begins
    assert len(stream) == first_zero + 3  # the final zero on three ticks, then nothing
    assert all(not v.any() for _, v in stream[first_zero:])
    assert_rate_bounded(motion + ticks)


def test_a_repeat_carries_a_fresh_stamp_and_the_last_command():
    s = primed(mode="passthrough", robot_timeout_s=5.0, human_timeout_s=1.0)
    s.on_human_twist(tw(T0 + MS), T0 + MS)
    assert s.deadline_ns() == T0 + MS + GAP_NS
    assert s.tick(T0 + 50 * MS).twist is None  # 49 ms of silence
    repeat = s.tick(T0 + 51 * MS).twist
    assert (repeat.stamp_ns, repeat.frame_id) == (T0 + 51 * MS, FRAME)
    np.testing.assert_array_equal(repeat.twist, H)


def test_output_stamp_human_repeats_with_a_fresh_stamp():
    s = primed(mode="passthrough", robot_timeout_s=5.0, output_stamp="human")
    s.on_human_twist(tw(T0 + MS), T0 + 3 * MS)
    assert s.tick(T0 + 60 * MS).twist.stamp_ns == T0 + 60 * MS


def test_inputs_faster_than_the_gap_get_one_output_each_and_no_repeat():
    s = primed(mode="passthrough", robot_timeout_s=5.0)
    humans = [T0 + k * 33 * MS for k in range(1, 30)]
    ticks = range(T0 + 5 * MS, humans[-1], WATCHDOG_NS)
    outputs = []
    for t, kind in sorted([(t, "human") for t in humans] + [(t, "tick") for t in ticks]):
        res = s.on_human_twist(tw(t), t) if kind == "human" else s.tick(t)
        if res.twist is not None:
            outputs.append(kind)
    assert outputs == ["human"] * len(humans)


def test_the_gripper_repeats_its_command_and_ends_with_three_zeros():
    s = primed(mode="passthrough", robot_timeout_s=5.0)
    s.on_robot_gripper(StampedScalar(T0, 0.01), T0)
    s.on_human_gripper(StampedScalar(T0 + MS, 0.02), T0 + MS)
    grippers = [
        (t, out.gripper.value)
        for t in range(T0 + 11 * MS, T0 + S, WATCHDOG_NS)
        if (out := s.tick(t)).gripper is not None
    ]
    assert grippers[:3] == [(T0 + 51 * MS, 0.02), (T0 + 101 * MS, 0.02), (T0 + 151 * MS, 0.02)]
    assert grippers[3:] == [(T0 + 201 * MS, 0.0), (T0 + 211 * MS, 0.0), (T0 + 221 * MS, 0.0)]


# ---------------------------------------------------------------- operator presence (issue 18)


def drive(s: FilterSession, start: int, end: int, human=FAST, robot=R) -> list:
    """Human and robot twists every 33 ms and ticks every 10 ms from start to end, as the node
    sees them: the (time, twist) published, in order."""
    humans = [(t, "human") for t in range(start, end, 33 * MS)]
    ticks = [(t, "tick") for t in range(start + 5 * MS, end, WATCHDOG_NS)]
    out = []
    for t, kind in sorted(humans + ticks):
        if kind == "human":
            s.on_robot_twist(tw(t, robot), t)
            res = s.on_human_twist(tw(t, human), t)
        else:
            res = s.tick(t)
        if res.twist is not None:
            out.append((t, res.twist.twist))
    return out


def test_ocip_robot_substitutes_the_planners_twist_for_a_zero_human_twist_while_present():
    s = defaults(mode="ocip_robot", max_output_gap_s=1.0)
    s.on_hand_tracked(True, T0)
    out = drive(s, T0 + MS, T0 + 300 * MS, human=np.zeros(6))
    np.testing.assert_allclose(out[-1][1], R)  # the baseline's rule: the operator is there


@pytest.mark.parametrize("mode", NODE_MODES)
def test_hand_tracked_false_stops_every_mode_and_keeps_it_stopped(mode):
    s = defaults(mode=mode)
    human = np.zeros(6) if mode == "ocip_robot" else R  # ocip_robot: the planner's twist alone
    moving = drive(s, T0 + MS, T0 + 200 * MS, human=human)
    assert vector_norm(moving[-1][1][:3]) > 0.05
    t = T0 + 201 * MS
    first = s.on_hand_tracked(False, t)
    assert vector_norm(first.twist.twist[:3]) < vector_norm(moving[-1][1][:3])
    after = drive(s, t + MS, t + S, human=human)
    first_zero = next(k for k, (_, v) in enumerate(after) if not v.any())
    assert after[first_zero][0] - t <= RAMP_NS + 2 * WATCHDOG_NS
    assert all(not v.any() for _, v in after[first_zero:])
    assert_rate_bounded([(t, first.twist.twist), *after], start=moving[-1])
    assert s.state("twist") is State.STOPPED
    assert s.counters["presence_stops"] == 1
    report = s.diagnostics(t + S)
    assert report.level == 0
    assert ("operator_present", "false") in report.key_values()


def test_the_next_fresh_human_input_after_hand_tracked_true_moves_the_arm_again():
    s = defaults(mode="passthrough")
    drive(s, T0 + MS, T0 + 200 * MS)
    s.on_hand_tracked(False, T0 + 201 * MS)
    drive(s, T0 + 202 * MS, T0 + 500 * MS)
    s.on_hand_tracked(True, T0 + 500 * MS)
    t = T0 + 501 * MS
    s.on_robot_twist(tw(t, R), t)
    out = s.on_human_twist(tw(t, FAST), t)
    assert out.twist.twist.any()
    assert s.state("twist") is State.FOLLOWING


def test_a_session_never_told_of_presence_keeps_the_deadman_alone():
    s = defaults(mode="ocip_robot")
    assert ("operator_present", "unknown") in s.diagnostics(T0).key_values()
    out = drive(s, T0 + MS, T0 + 300 * MS, human=np.zeros(6))
    assert out[-1][1].any()
    assert s.counters["presence_stops"] == 0


# ---------------------------------------------------------------- pause (issue 18)


def test_pause_ramps_to_zero_and_holds_whatever_the_inputs_do():
    s = defaults(mode="passthrough", robot_timeout_s=5.0)
    motion = up_to_speed(s)
    t = motion[-1][0] + 5 * MS
    first = s.pause(t)
    assert 0.0 < vector_norm(first.twist.twist[:3]) < vector_norm(FAST[:3])
    assert s.paused
    after = drive(s, t + MS, t + S)
    first_zero = next(k for k, (_, v) in enumerate(after) if not v.any())
    assert len(after) == first_zero + 3  # the final zeros, then nothing for any input
    assert after[first_zero][0] - t <= RAMP_NS + 2 * WATCHDOG_NS
    assert_rate_bounded([(t, first.twist.twist), *after], start=motion[-1])
    assert s.state("twist") is State.PAUSED
    assert ("output_state_twist", "PAUSED") in s.diagnostics(t + S).key_values()
    assert ("paused", "true") in s.diagnostics(t + S).key_values()


def test_resume_lets_the_next_fresh_human_input_move_the_arm():
    s = defaults(mode="passthrough", robot_timeout_s=5.0)
    t = up_to_speed(s)[-1][0]
    s.pause(t + MS)
    drive(s, t + 2 * MS, t + 500 * MS)
    s.resume(t + 500 * MS)
    assert not s.paused
    assert s.state("twist") is State.IDLE
    out = s.on_human_twist(tw(t + 501 * MS, FAST), t + 501 * MS)
    assert out.twist.twist.any()


def test_start_paused_starts_paused_until_resumed():
    s = defaults(mode="passthrough", start_paused=True)
    assert s.paused
    assert s.on_human_twist(tw(T0 + MS, FAST), T0 + MS).twist is None
    s.resume(T0 + 2 * MS)
    assert s.on_human_twist(tw(T0 + 3 * MS, FAST), T0 + 3 * MS).twist.twist.any()


# ---------------------------------------------------------------- c0 is the command sent (issue 18)


def test_with_the_clamp_active_c0_is_the_command_sent():
    # Eq. 3 with c0 the previous command published: W_c = m_R/2 (c0^2 - c^2) + m_H/2 (h0^2 - h^2)
    s = primed(mode="we", max_linear=0.05, robot_timeout_s=5.0, human_timeout_s=1.0)
    rng = np.random.default_rng(7)
    sent, h0, clamped = np.zeros(6), np.zeros(6), 0
    for k in range(1, 40):
        t = T0 + k * 33 * MS
        h = rng.uniform(-0.3, 0.3, 6)
        s.on_robot_twist(tw(t, R), t)
        out = s.on_human_twist(tw(t, h), t)
        c = s.config
        u_con = h - out.debug.e_c * _den(sent - h0, c.tolerance)  # Eq. 2 solved for c
        expected_w = 0.5 * c.m_r * (sent**2 - u_con**2) + 0.5 * c.m_h * (h0**2 - h**2)
        np.testing.assert_allclose(out.debug.effort, expected_w, rtol=1e-9, atol=1e-12)
        clamped += int(not np.allclose(out.twist.twist, u_con))
        sent, h0 = out.twist.twist, h
    assert clamped > 20  # the clamp made the command sent differ from the filter's output


def _den(diff: np.ndarray, tol: float) -> np.ndarray:
    """Eq. 2's denominator (c0 - h0) + s*tol, s = sign(c0 - h0), +1 at 0."""
    return diff + np.where(diff >= 0.0, tol, -tol)


def test_c0_after_a_stop_ramp_is_the_ramps_last_command():
    s = defaults(mode="we", robot_timeout_s=5.0, max_output_gap_s=1.0)
    t_h = up_to_speed(s)[-1][0]
    begin = t_h + 200 * MS - RAMP_NS - WATCHDOG_NS
    last = s.tick(begin).twist.twist  # the early stop's first command
    t = begin + 2 * MS
    s.on_robot_twist(tw(t, FAST), t)
    out = s.on_human_twist(tw(t, FAST), t)  # a fresh step resumes from the ramp
    # The filter was reset at the stop (h0 = 0); c0 is the ramp's command.
    cfg = s.config
    expected_w = 0.5 * cfg.m_r * (last**2 - FAST**2) + 0.5 * cfg.m_h * (0.0 - FAST**2)
    np.testing.assert_allclose(out.debug.effort, expected_w, rtol=1e-9, atol=1e-12)
