"""FilterSession.on_action and the whole-action arrangement (one 7-DOF filter over u)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from we_common.geometry import vector_norm
from we_filter.errors import WEFilterError
from we_filter.factory import MODES, make_filter
from we_filter.parameters import FilterSessionConfig
from we_filter.session import ACTION_LABELS, DEBUG_ROWS, WATCHDOG_PERIOD_S, FilterSession
from we_filter.stamped import StampedAction, StampedScalar, StampedTwist

# The we_numeric variants that differ from another mode only by a constant (epsilon) take the
# same code path: one of each solver is enough for the session tests.
SESSION_MODES = tuple(m for m in MODES if "_eps" not in m)

S = 1_000_000_000
MS = 1_000_000
T0 = 100 * S
FRAME = "panda_link0"
WATCHDOG_NS = round(WATCHDOG_PERIOD_S * S)
H = np.array([0.1, -0.05, 0.02, 0.2, -0.1, 0.05, 0.01])
R = np.array([0.08, 0.04, 0.02, 0.1, 0.1, -0.05, 0.02])
LIMITER_OFF = {"max_linear_accel": 0.0, "max_angular_accel": 0.0}
NO_LIMITS = {**LIMITER_OFF, "max_linear": 3.0, "max_angular": 6.0, "max_gripper": 1.0}
FAST = np.array([0.5, 0.0, 0.0, 0.0, 0.0, 1.0, 0.2])


def act(t_ns: int, vec, frame: str = FRAME) -> StampedAction:
    return StampedAction(t_ns, frame, np.asarray(vec, dtype=float))


def config(**params) -> FilterSessionConfig:
    return FilterSessionConfig(**{"frame_id": FRAME, **params})


def separate(s: FilterSession, human: StampedAction, robot: StampedAction, now, grad=None):
    """The four calls on_action stands for, in the node's order; their outputs."""
    return [
        s.on_robot_twist(robot.twist, now),
        s.on_robot_gripper(robot.gripper, now),
        s.on_human_twist(human.twist, now, grad=None if grad is None else grad[:6]),
        s.on_human_gripper(human.gripper, now, grad=None if grad is None else grad[6:]),
    ]


def assert_same_as_separate(out, outputs):
    """``out`` (one on_action) publishes what the separate calls published last, their events
    in order, and their filter steps' debug joined over the seven DOF."""
    twists = [o.twist for o in outputs if o.twist is not None]
    grippers = [o.gripper for o in outputs if o.gripper is not None]
    if twists:
        assert (out.twist.stamp_ns, out.twist.frame_id) == (twists[-1].stamp_ns,
                                                            twists[-1].frame_id)  # fmt: skip
        np.testing.assert_array_equal(out.twist.twist, twists[-1].twist)
    else:
        assert out.twist is None
    assert out.gripper == (grippers[-1] if grippers else None)
    assert out.events == tuple(e for o in outputs for e in o.events)
    debugs = [o.debug for o in outputs if o.debug is not None]
    if not debugs:
        assert out.debug is None
        return
    assert out.debug.labels == tuple(label for d in debugs for label in d.labels)
    for name in ("e_r", "e_c", "effort", "accepted"):
        np.testing.assert_array_equal(
            getattr(out.debug, name), np.concatenate([getattr(d, name) for d in debugs])
        )


# ---------------------------------------------------------------- on_action, split arrangement

_value = st.one_of(st.floats(-1.0, 1.0), st.sampled_from([0.0, math.nan, 0.6]))
_step = st.tuples(
    st.sampled_from([0, 5 * MS, 20 * MS, 60 * MS, 250 * MS, -S]),  # clock advance (a jump back)
    st.sampled_from([0, 10 * MS, -10 * MS, 300 * MS]),  # human stamp behind the clock
    st.sampled_from([0, 10 * MS, 200 * MS]),  # robot stamp behind the clock (200 ms: stale)
    st.lists(_value, min_size=7, max_size=7),
    st.lists(_value, min_size=7, max_size=7),
    st.lists(st.floats(-1.0, 1.0), min_size=7, max_size=7),
    st.sampled_from([FRAME, "", "world"]),
    st.booleans(),  # a watchdog tick before the inputs
)


@pytest.mark.parametrize("mode", SESSION_MODES)
@settings(max_examples=40, deadline=None)
@given(
    steps=st.lists(_step, min_size=1, max_size=20),
    limiter=st.booleans(),
)
def test_on_action_equals_the_four_separate_calls_on_random_streams(mode, steps, limiter):
    params = {"mode": mode, "robot_timeout_s": 0.15, "human_timeout_s": 0.2,
              **({} if limiter else LIMITER_OFF)}  # fmt: skip
    joined, apart = FilterSession(config(**params)), FilterSession(config(**params))
    now = T0
    for advance, h_back, r_back, h, r, g, frame, tick in steps:
        now += advance
        if tick:
            t_joined, t_apart = joined.tick(now), apart.tick(now)
            assert_same_as_separate(t_joined, [t_apart])
        human, robot = act(now - h_back, h, frame), act(now - r_back, r, frame)
        grad = np.array(g) if mode == "mig" else None
        out = joined.on_action(human, robot, now, grad=grad)
        assert_same_as_separate(out, separate(apart, human, robot, now, grad))
        assert joined.counters == apart.counters
        assert joined.deadline_ns() == apart.deadline_ns()
    assert joined.diagnostics(now).key_values() == apart.diagnostics(now).key_values()


def test_on_action_with_a_stale_robot_input_stops_both_channels_as_the_separate_calls_do():
    joined = FilterSession(config(mode="passthrough", robot_timeout_s=0.1, **LIMITER_OFF))
    apart = FilterSession(config(mode="passthrough", robot_timeout_s=0.1, **LIMITER_OFF))
    for s in (joined, apart):
        s.on_action(act(T0, H), act(T0, R), T0)  # moving
    now = T0 + 150 * MS
    human, robot = act(now, H), act(T0, R)  # the robot action of T0 again, 150 ms old: stale
    out = joined.on_action(human, robot, now)
    assert_same_as_separate(out, separate(apart, human, robot, now))
    np.testing.assert_array_equal(out.action, np.zeros(7))
    assert out.debug is None
    assert joined.counters["stale_robot"] == 2  # the twist and the gripper
    assert joined.counters == apart.counters
    assert [e.key for e in out.events] == ["stale_robot twist", "stale_robot gripper"]


def test_on_action_publishes_one_output_with_a_debug_over_the_seven_dofs():
    s = FilterSession(config(mode="we", **NO_LIMITS))
    out = s.on_action(act(T0, H), act(T0, R), T0)
    twist_ref = make_filter("we", dof=6).step(H[:6], R[:6])
    grip_ref = make_filter("we", dof=1).step(H[6:], R[6:])
    np.testing.assert_array_equal(out.action, np.append(twist_ref.u_con, grip_ref.u_con))
    assert out.debug.labels == ACTION_LABELS
    assert out.debug.channel == "action"
    np.testing.assert_array_equal(out.debug.effort, np.append(twist_ref.effort, grip_ref.effort))
    (rows, n_rows, stride0), (dofs, n_dof, stride1) = out.debug.layout()
    assert rows.split(",") == list(DEBUG_ROWS)
    assert dofs == "vx,vy,vz,wx,wy,wz,g"
    assert (n_rows, stride0, n_dof, stride1) == (4, 28, 7, 7)


def test_on_action_with_a_non_finite_twist_part_filters_the_gripper_only():
    s = FilterSession(config(mode="passthrough", **NO_LIMITS))
    bad = H.copy()
    bad[1] = math.nan
    out = s.on_action(act(T0, bad), act(T0, R), T0)
    assert out.twist is None
    assert out.gripper == StampedScalar(T0, H[6])
    assert out.action is None
    assert out.debug.labels == ("g",)
    assert s.counters["dropped_nonfinite"] == 1
    assert "dropped human twist input: non-finite value" in out.events[0].message


def test_action_property_is_none_unless_twist_and_gripper_are_published():
    s = FilterSession(config(mode="passthrough", **NO_LIMITS))
    assert s.on_action(act(T0, H), act(T0, R), T0).action.shape == (7,)
    assert s.on_robot_twist(StampedTwist(T0 + MS, FRAME, R[:6]), T0 + MS).action is None


@pytest.mark.parametrize("whole_action", [False, True])
def test_on_action_refuses_inputs_that_are_not_stamped_actions(whole_action):
    s = FilterSession(config(), whole_action=whole_action)
    with pytest.raises(WEFilterError, match="StampedAction inputs; got StampedTwist for human"):
        s.on_action(StampedTwist(T0, FRAME, H[:6]), act(T0, R), T0)


@pytest.mark.parametrize("whole_action", [False, True])
def test_on_action_refuses_a_gradient_that_is_not_seven_numbers(whole_action):
    s = FilterSession(config(mode="mig"), whole_action=whole_action)
    with pytest.raises(WEFilterError, match=r"grad must have shape \(7,\); got shape \(6,\)"):
        s.on_action(act(T0, H), act(T0, R), T0, grad=np.zeros(6))


# ---------------------------------------------------------------- whole-action arrangement


def whole(**params) -> FilterSession:
    return FilterSession(config(**params), whole_action=True)


@pytest.mark.parametrize(
    ("method", "args"),
    [
        ("on_human_twist", (StampedTwist(T0, FRAME, H[:6]), T0)),
        ("on_robot_twist", (StampedTwist(T0, FRAME, R[:6]), T0)),
        ("on_human_gripper", (StampedScalar(T0, 0.01), T0)),
        ("on_robot_gripper", (StampedScalar(T0, 0.01), T0)),
    ],
)
def test_whole_action_refuses_the_split_inputs_naming_the_arrangement(method, args):
    s = whole()
    with pytest.raises(WEFilterError, match=f"{method} is not available in the whole-action"):
        getattr(s, method)(*args)
    with pytest.raises(WEFilterError, match="whole-action arrangement"):
        s.handle(method.removeprefix("on_"), args[0], T0)


def test_whole_action_is_off_by_default_and_keyword_only():
    assert not FilterSession(config()).whole_action
    assert whole().whole_action
    with pytest.raises(TypeError):
        FilterSession(config(), True)  # type: ignore[misc]


@pytest.mark.parametrize("mode", SESSION_MODES)
def test_whole_action_is_one_seven_dof_core_filter_step_without_active_limits(mode):
    s = whole(mode=mode, **NO_LIMITS)
    ref = make_filter(mode, dof=7)
    rng = np.random.default_rng(7)
    t = T0
    for _ in range(40):
        t += 20 * MS
        u_h, u_r, grad = rng.normal(0, 0.1, 7), rng.normal(0, 0.1, 7), rng.normal(0, 1.0, 7)
        grad = grad if mode == "mig" else None
        out = s.on_action(act(t, u_h), act(t, u_r), t, grad=grad)
        expected = ref.step(u_h, u_r, grad=grad)
        np.testing.assert_array_equal(out.action, expected.u_con)
        np.testing.assert_array_equal(out.debug.accepted, expected.accepted)
        np.testing.assert_array_equal(out.debug.effort, expected.effort)
        assert out.debug.labels == ACTION_LABELS
        assert (out.twist.frame_id, out.twist.stamp_ns, out.gripper.stamp_ns) == (FRAME, t, t)


def test_whole_action_differs_from_the_split_where_eq1_over_seven_dofs_rejects():
    # The twists agree (u_H·u_R = 0.01 > 0) but the gripper opposes the robot's (-0.25): Eq. 1
    # over the whole vector sums to -0.24 and rejects all seven DOFs (MDA: zero); per channel the
    # twist is accepted and only the gripper rejected.
    u_h = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0, -0.5])
    u_r = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5])
    assert float(u_h[:6] @ u_r[:6]) > 0
    assert float(u_h @ u_r) < 0
    whole_out = whole(mode="mda", **NO_LIMITS).on_action(act(T0, u_h), act(T0, u_r), T0)
    split_out = FilterSession(config(mode="mda", **NO_LIMITS)).on_action(
        act(T0, u_h), act(T0, u_r), T0
    )
    np.testing.assert_array_equal(whole_out.action, np.zeros(7))
    assert not whole_out.debug.accepted.any()
    np.testing.assert_array_equal(split_out.action, [0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(split_out.debug.accepted, [True] * 6 + [False])


def test_whole_action_twist_is_rate_limited_as_the_split_one_and_the_gripper_clamped():
    split, joined = FilterSession(config(mode="passthrough")), whole(mode="passthrough")
    for k in range(8):  # from rest to FAST: the default limiter ramps the twist
        t = T0 + k * 33 * MS
        a = split.on_action(act(t, FAST), act(t, R), t)
        b = joined.on_action(act(t, FAST), act(t, R), t)
        np.testing.assert_array_equal(b.twist.twist, a.twist.twist)
        assert b.gripper.value == a.gripper.value == pytest.approx(0.1)  # max_gripper
    np.testing.assert_array_equal(b.twist.twist, FAST[:6])
    assert joined.counters["rate_limited"] == split.counters["rate_limited"] == 3
    assert joined.counters["clamped"] == 8


def test_whole_action_clamps_linear_and_angular_norms():
    s = whole(mode="passthrough", max_linear=0.05, max_angular=0.1, **LIMITER_OFF)
    out = s.on_action(act(T0, [0.3, 0.4, 0.0, 0.0, 0.0, 1.0, 0.0]), act(T0, R), T0)
    np.testing.assert_allclose(out.twist.twist, [0.03, 0.04, 0.0, 0.0, 0.0, 0.1])
    assert s.counters["clamped"] == 1


def test_whole_action_deadman_ramps_the_twist_zeroes_the_gripper_and_holds():
    s = whole(mode="passthrough", robot_timeout_s=5.0, max_output_gap_s=1.0)
    t = T0
    for k in range(5):
        t = T0 + k * 40 * MS
        s.on_action(act(t, FAST), act(t, R), t)
    deadline = t + 200 * MS
    outputs = []
    for tick in range(t + WATCHDOG_NS, deadline + S, WATCHDOG_NS):
        out = s.tick(tick)
        if out.twist is not None:
            outputs.append((tick, out))
    norms = [vector_norm(o.twist.twist[:3]) for _, o in outputs]
    assert norms == sorted(norms, reverse=True)
    assert norms[0] > 0.0
    first_zero = next(k for k, (_, o) in enumerate(outputs) if not o.action.any())
    assert outputs[first_zero][0] < deadline
    # Issue 18: the final zero goes out on three consecutive ticks (it was once).
    assert len(outputs) == first_zero + 3
    assert all(not o.action.any() for _, o in outputs[first_zero:])
    assert all(o.gripper.value == 0.0 for _, o in outputs)  # the gripper stops at once
    report = s.diagnostics(deadline + S)
    assert report.holding_twist
    assert report.holding_gripper
    assert s.counters["deadman_stops"] == 1
    assert s.deadline_ns() is None


def test_whole_action_stale_robot_input_publishes_zero_twist_and_gripper():
    s = whole(mode="passthrough")
    out = s.on_action(act(T0, H), act(T0 - S, R), T0)  # the robot action is a second old
    np.testing.assert_array_equal(out.action, np.zeros(7))
    assert out.debug is None
    assert s.counters["stale_robot"] == 1
    assert out.events[0].message.startswith("robot action input stale (robot_timeout_s")


def test_whole_action_refuses_a_non_finite_action_with_a_clear_message():
    s = whole(mode="passthrough", **NO_LIMITS)
    bad = H.copy()
    bad[6] = math.inf
    out = s.on_action(act(T0, bad), act(T0, R), T0)
    assert (out.twist, out.gripper, out.debug) == (None, None, None)
    assert s.counters["dropped_nonfinite"] == 1
    assert out.events[0].message.startswith("dropped human action input: non-finite value")


def test_whole_action_refuses_an_action_in_another_frame():
    s = whole(mode="passthrough", **NO_LIMITS)
    out = s.on_action(act(T0, H, frame="world"), act(T0, R), T0)
    assert out.twist is None
    assert s.counters["frame_refused"] == 1
    assert "refused human action: frame_id 'world'" in out.events[0].message


def test_whole_action_diagnostics_report_the_twist_and_gripper_columns():
    s = whole(mode="mda", **NO_LIMITS)
    u_r = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1])
    t = T0
    for u_h in (u_r, -u_r, u_r, u_r):  # accepted, rejected (all seven), accepted twice
        t += MS
        s.on_action(act(t, u_h), act(t, u_r), t)
    report = s.diagnostics(t)
    assert report.per_dof_acceptance_eq5 == pytest.approx(0.75)
    assert report.per_dof_acceptance_eq5_by_dof == pytest.approx((0.75,) * 6)
    assert report.gripper_per_dof_acceptance_eq5 == pytest.approx(0.75)
    assert report.action_acceptance_eq8 == pytest.approx(0.75)
    assert report.window_steps == 4
    assert (s.counters["twist_steps"], s.counters["gripper_steps"]) == (4, 4)


def test_whole_action_eq8_is_the_product_over_all_seven_dofs():
    s = whole(mode="passthrough", **NO_LIMITS)
    gripper_only = np.array([0.0] * 6 + [0.05])
    t = T0
    for u_h in (gripper_only, np.zeros(7), H):  # accepted (the gripper alone), idle, accepted
        t += MS
        s.on_action(act(t, u_h), act(t, R), t)
    report = s.diagnostics(t)
    assert report.per_dof_acceptance_eq5 == 1.0  # passthrough flags every DOF accepted
    assert report.action_acceptance_eq8 == pytest.approx(2 / 3)


@pytest.mark.parametrize("mode", ["we", "mda", "ocip_robot", "mig", "passthrough"])
@pytest.mark.parametrize("whole_action", [False, True])
def test_eq8_is_the_share_of_the_windows_steps_with_a_positive_action_product(mode, whole_action):
    """Reference: the core filters stepped directly, one 7-DOF or a 6-DOF and a 1-DOF."""
    cfg = config(mode=mode, diagnostics_window=25, **NO_LIMITS)
    s = FilterSession(cfg, whole_action=whole_action)
    parts = [slice(0, 7)] if whole_action else [slice(0, 6), slice(6, 7)]
    refs = [make_filter(mode, dof=p.stop - p.start) for p in parts]
    rng = np.random.default_rng(7)
    action, twist = [], []
    for k in range(40):
        t = T0 + k * 10 * MS
        u_h, u_r, grad = (rng.normal(0.0, 0.05, 7) for _ in range(3))
        if k % 5 == 0:
            u_h[:6] = 0.0  # the operator only works the gripper
        if k % 7 == 0:
            u_h[:] = 0.0  # idle
        s.on_action(act(t, u_h), act(t, u_r), t, grad=grad)
        steps = [ref.step(u_h[p], u_r[p], grad=grad[p]) for ref, p in zip(refs, parts, strict=True)]
        u_con = np.concatenate([res.u_con for res in steps])
        action.append(float(np.dot(u_h, u_con)) > 0.0)
        twist.append(float(np.dot(u_h[:6], u_con[:6])) > 0.0)
    report = s.diagnostics(t)
    assert report.action_acceptance_eq8 == pytest.approx(np.mean(action[-25:]), abs=1e-12)
    assert report.twist_acceptance_eq8 == pytest.approx(np.mean(twist[-25:]), abs=1e-12)
    assert 0.0 < np.mean(action[-25:]) < 1.0


def test_split_on_action_pairs_the_twist_with_its_own_actions_gripper():
    s = FilterSession(config(mode="passthrough", **NO_LIMITS))
    gripper_only = np.array([0.0] * 6 + [0.05])
    s.on_action(act(T0, gripper_only), act(T0, R), T0)  # the twist steps before the gripper
    s.on_action(act(T0 + MS, np.zeros(7)), act(T0 + MS, R), T0 + MS)  # idle: rejected
    assert s.diagnostics(T0 + MS).action_acceptance_eq8 == 0.5


def test_whole_action_mode_change_rebuilds_the_seven_dof_filter():
    s = whole(mode="we", **NO_LIMITS)
    s.on_action(act(T0, H), act(T0, R), T0)
    s.reconfigure(s.config.with_changes({"mode": "mda"}))
    out = s.on_action(act(T0 + MS, H), act(T0 + MS, R), T0 + MS)
    np.testing.assert_array_equal(out.action, make_filter("mda", dof=7).step(H, R).u_con)


_any = st.one_of(st.floats(-2.0, 2.0), st.sampled_from([math.nan, math.inf, 0.0]))


@settings(max_examples=60, deadline=None)
@given(
    steps=st.lists(
        st.tuples(st.integers(-20 * MS, 300 * MS), st.integers(-5 * MS, 150 * MS),
                  st.lists(_any, min_size=7, max_size=7), st.lists(_any, min_size=7, max_size=7),
                  st.booleans()),
        max_size=30,
    ),
    mode=st.sampled_from(["we", "mda", "ocip_robot", "passthrough"]),
    limiter=st.booleans(),
)  # fmt: skip
def test_whole_action_never_raises_and_publishes_only_finite_commands_within_limits(
    steps, mode, limiter
):
    s = whole(mode=mode, max_linear=0.3, max_angular=0.5, max_gripper=0.05,
              **({} if limiter else LIMITER_OFF))  # fmt: skip
    now = T0
    for back, advance, h, r, tick in steps:
        now += advance
        out = s.tick(now) if tick else s.on_action(act(now - back, h), act(now, r), now)
        if out.twist is not None:
            v = out.twist.twist
            assert np.isfinite(v).all()
            assert vector_norm(v[:3]) <= 0.3
            assert vector_norm(v[3:]) <= 0.5
            assert out.gripper is not None  # the action channel publishes both parts
        if out.gripper is not None:
            assert abs(out.gripper.value) <= 0.05


# ---------------------------------------------------------------- numeric solver counts


def numeric_stream(whole_action: bool, steps=30, seed=0):
    """A we_numeric session (both arrangements) and a 7-DOF NumericWEFilter fed the same random
    actions by on_action, every 33 ms; the last output."""
    s = FilterSession(config(mode="we_numeric", tolerance=0.01, **NO_LIMITS),
                      whole_action=whole_action)  # fmt: skip
    ref = make_filter("we_numeric", dof=7, tolerance=0.01)
    rng = np.random.default_rng(seed)
    t, out = T0, None
    for _ in range(steps):
        t += 33 * MS
        h, r = rng.normal(0.0, 0.1, 7), rng.normal(0.0, 0.1, 7)
        out = s.on_action(act(t, h), act(t, r), t)
        expected = ref.step(h, r)
    return s, ref, expected, out, t


@pytest.mark.parametrize("whole_action", [False, True])
def test_diagnostics_carry_the_numeric_solver_counts_summed_over_the_channels(whole_action):
    s, ref, _, _, t = numeric_stream(whole_action)
    stats = ref.stats  # per-DOF solves: the 6 + 1 DOF channels add up to the 7-DOF filter
    assert stats.converged > 0  # the counts differ from each other
    assert stats.returned_x0 < stats.solved
    assert s.solver_stats() == stats
    report = s.diagnostics(t)
    assert report.solver == stats
    values = dict(report.key_values())
    assert [values[k] for k in ("numeric_solved", "numeric_converged", "numeric_returned_x0",
                                "numeric_violated")] == [
        str(stats.solved), str(stats.converged), str(stats.returned_x0), str(stats.violated)
    ]  # fmt: skip


@pytest.mark.parametrize("whole_action", [False, True])
def test_the_last_steps_solver_flags_over_the_action_are_the_filters(whole_action):
    _, _, expected, out, _ = numeric_stream(whole_action, steps=5)
    assert out.solver.labels == ACTION_LABELS
    assert out.solver.channel == "action"
    for name in ("solved", "converged", "returned_x0", "violated", "status"):
        np.testing.assert_array_equal(getattr(out.solver, name), getattr(expected, name))


def test_the_burst_is_one_failed_solve_per_dof_returning_x0_and_violating_e_c():
    s = FilterSession(config(mode="we_numeric", tolerance=0.01, **NO_LIMITS))
    t = T0
    for h in (0.1, 1.0, 1.0):  # u_H 0.1 -> 1.0 against u_R = 0.1 (we_filter.numeric)
        t += 33 * MS
        s.on_action(act(t, np.full(7, h)), act(t, np.full(7, 0.1)), t)
    values = dict(s.diagnostics(t).key_values())
    counts = [values[k] for k in ("numeric_solved", "numeric_converged", "numeric_returned_x0",
                                  "numeric_violated")]  # fmt: skip
    assert counts == ["7", "0", "7", "7"]
