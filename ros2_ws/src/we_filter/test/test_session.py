"""FilterSession: the filter node's behaviour and every safety rule, without ROS."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from we_filter.errors import WEFilterError
from we_filter.factory import make_filter
from we_filter.parameters import SessionConfig
from we_filter.session import (
    DEBUG_ROWS,
    TWIST_LABELS,
    FilterSession,
    SessionOutput,
    clamp_norm,
)
from we_filter.stamped import StampedScalar, StampedTwist

S = 1_000_000_000  # ns per second
MS = 1_000_000
T0 = 100 * S
FRAME = "panda_link0"
H = np.array([0.1, -0.05, 0.02, 0.2, -0.1, 0.05])
R = np.array([0.08, 0.04, 0.02, 0.1, 0.1, -0.05])


def tw(t_ns: int, vec=H, frame: str = FRAME) -> StampedTwist:
    return StampedTwist(t_ns, frame, np.asarray(vec, dtype=float))


def session(**params) -> FilterSession:
    return FilterSession(SessionConfig.from_parameters(params))


def primed(**params) -> FilterSession:
    """A session with a fresh robot twist at T0."""
    s = session(**params)
    s.on_robot_twist(tw(T0, R), T0)
    return s


# ---------------------------------------------------------------- the filter step


@pytest.mark.parametrize("mode", ["we", "mda", "ocip_robot", "passthrough"])
def test_each_human_twist_is_one_core_filter_step_with_the_latest_robot_twist(mode):
    s = session(mode=mode, max_linear=10.0, max_angular=20.0)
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
    s = FilterSession(SessionConfig(mode="mig", max_linear=10.0, max_angular=20.0))
    s.on_robot_twist(tw(T0, R), T0)
    grad = -H  # a cost that the human's action decreases
    out = s.on_human_twist(tw(T0 + MS), T0 + MS, grad=grad)
    expected = make_filter("mig", dof=6).step(H, R, grad=grad)
    np.testing.assert_array_equal(out.twist.twist, expected.u_con)
    np.testing.assert_array_equal(out.debug.accepted, expected.accepted)


def test_mig_is_not_a_node_parameter_value():
    with pytest.raises(WEFilterError, match="'mode' = 'mig' is not one of"):
        SessionConfig().with_changes({"mode": "mig"})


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


def test_deadman_publishes_one_zero_twist_then_holds():
    s = primed(mode="passthrough", human_timeout_s=0.2, robot_timeout_s=5.0)
    s.on_human_twist(tw(T0 + MS), T0 + MS)
    assert s.tick(T0 + 200 * MS).twist is None  # 199 ms old: still fresh
    stop = s.tick(T0 + 201 * MS)
    np.testing.assert_array_equal(stop.twist.twist, np.zeros(6))
    assert stop.twist.frame_id == FRAME
    assert stop.twist.stamp_ns == T0 + 201 * MS
    assert s.tick(T0 + 300 * MS) == SessionOutput()
    assert s.counters["deadman_stops"] == 1


def test_deadman_resumes_with_the_next_fresh_human_twist():
    s = primed(mode="passthrough", human_timeout_s=0.2, robot_timeout_s=5.0)
    s.on_human_twist(tw(T0 + MS), T0 + MS)
    s.tick(T0 + 300 * MS)
    out = s.on_human_twist(tw(T0 + 400 * MS), T0 + 400 * MS)
    np.testing.assert_array_equal(out.twist.twist, H)


def test_deadman_reports_its_deadline():
    s = primed(mode="passthrough", human_timeout_s=0.25)
    assert s.deadline_ns() is None
    s.on_human_twist(tw(T0 + MS), T0 + 2 * MS)
    assert s.deadline_ns() == T0 + MS + 250 * MS


def test_nothing_is_published_before_any_human_input():
    assert primed().tick(T0 + 10 * S) == SessionOutput()


def test_gripper_deadman_is_independent_of_the_twist():
    s = primed(mode="passthrough", human_timeout_s=0.2, robot_timeout_s=5.0)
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
        SessionConfig.from_parameters({name: value})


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


def test_diagnostics_report_the_acceptance_ratio_over_the_window():
    s = primed(mode="mda", diagnostics_window=2)
    t = T0
    for u_h in (R, -R, R):  # mda accepts the robot's direction, rejects the opposite one
        t += MS
        s.on_human_twist(tw(t, u_h), t)
    report = s.diagnostics(t)
    assert report.window_steps == 2
    assert report.acceptance_ratio == pytest.approx(0.5)
    assert report.mode == "mda"


def test_diagnostics_count_drops_and_report_them_since_the_last_report():
    s = primed()
    s.on_human_twist(tw(T0 + MS, [math.nan] * 6), T0 + MS)
    first = s.diagnostics(T0 + S)
    second = s.diagnostics(T0 + 2 * S)
    assert first.counters["dropped_nonfinite"] == 1
    assert first.new_counts["dropped_nonfinite"] == 1
    assert second.new_counts["dropped_nonfinite"] == 0
    assert first.level == 1


def test_diagnostics_warn_while_the_deadman_holds():
    s = primed(mode="passthrough", robot_timeout_s=5.0)
    s.on_human_twist(tw(T0 + MS), T0 + MS)
    s.tick(T0 + S)
    report = s.diagnostics(T0 + S)
    assert report.level == 1
    assert "dead-man" in report.message
    assert ("holding_twist", "true") in report.key_values()


def test_diagnostics_error_after_frame_refusals():
    s = primed()
    s.on_human_twist(tw(T0 + MS, frame="world"), T0 + MS)
    assert s.diagnostics(T0 + S).level == 2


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
@given(st.lists(_event, max_size=60), st.sampled_from(["we", "mda", "ocip_robot", "passthrough"]))
def test_any_input_sequence_never_raises_and_publishes_only_finite_commands_within_limits(
    events, mode
):
    s = session(mode=mode, max_linear=0.3, max_angular=0.5, max_gripper=0.05)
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
