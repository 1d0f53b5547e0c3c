"""Simulated operator profiles, driven against an ideal point-mass hand (no physics)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from sim_operator.errors import SimOperatorError
from sim_operator.jitter import TrackerJitter
from sim_operator.operator import OperatorObservation, OperatorPhase, SimulatedOperator
from sim_operator.profiles import DEFAULT_PROFILES, PROFILES, OperatorProfile, profile_by_name
from sim_operator.task import OperatorTask
from sim_operator.tracker_noise import AXES, JitterStats, load_tracker_noise
from we_common.twist_shaping import TwistShaping, dead_band

DT = 1.0 / 20.0
DOWN = np.array([1.0, 0.0, 0.0, 0.0])  # gripper pointing down, [x, y, z, w]
OBJECT = np.array([0.55, -0.15, 0.10])
BIN = np.array([0.45, 0.30, 0.0])
GRASP_OFFSET = np.array([0.0, 0.0, 0.06])


def _task() -> OperatorTask:
    return OperatorTask(
        grasp_offset=np.array([0.0, 0.0, 0.06]),
        approach_height=0.10,
        lift_height=0.20,
        place_offset=np.array([0.0, 0.0, 0.30]),
        grasp_quaternion=DOWN,
    )


def _quat_from_rotvec(w: np.ndarray) -> np.ndarray:
    angle = float(np.linalg.norm(w))
    if angle < 1e-12:
        return np.array([0.0, 0.0, 0.0, 1.0])
    axis = w / angle
    return np.concatenate([axis * math.sin(angle / 2), [math.cos(angle / 2)]])


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ]
    )


class PointHand:
    """Integrates the action exactly; the object sticks to a closed hand near it."""

    def __init__(self) -> None:
        self.p = np.array([0.3, 0.0, 0.4])
        self.q = DOWN.copy()
        self.opening = 0.08
        self.obj = OBJECT.copy()
        self.t = 0.0

    def observe(self) -> OperatorObservation:
        return OperatorObservation(
            self.t, self.p.copy(), self.q.copy(), self.opening, self.obj.copy(), BIN
        )

    def apply(self, u: np.ndarray) -> None:
        held = self.opening < 0.03 and np.linalg.norm(self.obj + GRASP_OFFSET - self.p) < 0.03
        self.p = self.p + u[:3] * DT
        self.q = _qmul(_quat_from_rotvec(u[3:6] * DT), self.q)
        self.opening = float(np.clip(self.opening + u[6] * DT, 0.0, 0.08))
        if held:
            self.obj = self.p - GRASP_OFFSET
        self.t += DT


def _drive(profile: OperatorProfile, seed: int, seconds: float = 60.0):
    hand = PointHand()
    op = SimulatedOperator(profile, _task(), np.random.default_rng(seed), DT)
    actions, phases, observations = [], [], []
    for _ in range(round(seconds / DT)):
        obs = hand.observe()
        u = op.act(obs)
        actions.append(u)
        phases.append(op.phase)
        observations.append(obs)
        hand.apply(u)
        if op.phase is OperatorPhase.DONE:
            break
    return np.array(actions), phases, observations, hand, op


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_every_profile_completes_pick_and_place_with_an_ideal_hand(name):
    _, phases, _, hand, _ = _drive(PROFILES[name], seed=3)
    assert phases[-1] is OperatorPhase.DONE
    np.testing.assert_allclose(hand.obj[:2], BIN[:2], atol=0.03)


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_same_seed_gives_the_same_actions(name):
    a, *_ = _drive(PROFILES[name], seed=11, seconds=10.0)
    b, *_ = _drive(PROFILES[name], seed=11, seconds=10.0)
    np.testing.assert_array_equal(a, b)


def test_different_seeds_give_different_tremor():
    a, *_ = _drive(PROFILES["careful"], seed=1, seconds=5.0)
    b, *_ = _drive(PROFILES["careful"], seed=2, seconds=5.0)
    assert not np.allclose(a, b)


def _overspeed_fraction(name: str) -> float:
    """Fraction of ticks faster than 1.5 times the profile's own speed limit, over three seeds."""
    profile = PROFILES[name]
    fractions = []
    for seed in range(3):
        actions, *_ = _drive(profile, seed=seed)
        speed = np.linalg.norm(actions[:, :3], axis=1)
        fractions.append(np.mean(speed > 1.5 * profile.max_speed))
    return float(np.mean(fractions))


def test_aggressive_operator_makes_over_fast_bursts_far_more_often_than_careful():
    aggressive = _overspeed_fraction("aggressive")
    assert aggressive > 0.02
    assert aggressive > 5.0 * _overspeed_fraction("careful")


def test_backouts_move_away_from_the_goal_near_it():
    eager = dataclasses.replace(PROFILES["careful"], backout_rate=5.0, tremor=0.0)
    actions, phases, observations, *_ = _drive(eager, seed=0)
    away = 0
    for u, phase, obs in zip(actions, phases, observations, strict=True):
        if phase is OperatorPhase.DESCEND:
            to_goal = OBJECT + GRASP_OFFSET - obs.ee_position
            if np.dot(u[:3], to_goal) < 0.0:
                away += 1
    assert away >= 3


def test_without_backouts_tremor_or_bursts_the_operator_never_moves_away_while_descending():
    calm = dataclasses.replace(
        PROFILES["careful"], backout_rate=0.0, tremor=0.0, overspeed_rate=0.0, reaction_delay=0.0
    )
    actions, phases, observations, *_ = _drive(calm, seed=0)
    for u, phase, obs in zip(actions, phases, observations, strict=True):
        if phase is OperatorPhase.DESCEND:
            to_goal = OBJECT + GRASP_OFFSET - obs.ee_position
            assert np.dot(u[:3], to_goal) >= 0.0


def test_grasp_disagreeing_operator_turns_to_its_preferred_yaw():
    profile = dataclasses.replace(PROFILES["grasp_disagreeing"], tremor=0.0)
    _, phases, _, hand, _ = _drive(profile, seed=0, seconds=8.0)
    # yaw of the hand relative to the planner's grasp orientation, about base z
    rel = _qmul(hand.q, np.array([-DOWN[0], -DOWN[1], -DOWN[2], DOWN[3]]))
    yaw = 2.0 * math.atan2(rel[2], rel[3])
    assert yaw == pytest.approx(profile.grasp_yaw_offset, abs=0.02)


def test_reaction_delay_hides_a_pose_jump_for_the_delay():
    profile = dataclasses.replace(
        PROFILES["careful"], tremor=0.0, overspeed_rate=0.0, backout_rate=0.0, reaction_delay=0.3
    )
    op = SimulatedOperator(profile, _task(), np.random.default_rng(0), DT)
    hand = PointHand()
    first = op.act(hand.observe())
    hand.p = hand.p + np.array([0.0, 0.05, 0.0])  # the arm jumps after the first tick
    responses = []
    for k in range(1, 10):
        hand.t = k * DT
        responses.append(op.act(hand.observe()))
    delay_ticks = round(0.3 / DT)  # responses[j] is tick j + 1; the jump is seen at tick 1 + delay
    for u in responses[:delay_ticks]:
        np.testing.assert_array_equal(u[:3], first[:3])
    assert not np.allclose(responses[delay_ticks][:3], first[:3], atol=1e-3)


def test_observations_must_advance_in_time():
    op = SimulatedOperator(PROFILES["careful"], _task(), np.random.default_rng(0), DT)
    hand = PointHand()
    op.act(hand.observe())
    with pytest.raises(SimOperatorError, match="is not after"):
        op.act(hand.observe())


def test_a_non_finite_observation_is_refused_with_its_time():
    op = SimulatedOperator(PROFILES["careful"], _task(), np.random.default_rng(0), DT)
    seen = dataclasses.replace(PointHand().observe(), ee_position=np.array([0.4, np.nan, 0.3]))
    with pytest.raises(SimOperatorError, match=r"observation at t=0\.0 s has a non-finite value"):
        op.act(seen)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("reaction_delay", -0.1, "reaction_delay"),
        ("gain", 0.0, "gain must be > 0"),
        ("tremor", math.nan, "tremor"),
        ("overspeed_factor", 0.5, "overspeed_factor"),
    ],
)
def test_bad_profile_values_are_refused_by_name(field, value, message):
    with pytest.raises(SimOperatorError, match=message):
        dataclasses.replace(PROFILES["careful"], **{field: value})


def test_unknown_profile_name_lists_the_choices():
    with pytest.raises(SimOperatorError, match="careful"):
        profile_by_name("sloppy")


def test_task_refuses_a_wrongly_shaped_offset():
    with pytest.raises(SimOperatorError, match="grasp_offset"):
        dataclasses.replace(_task(), grasp_offset=np.zeros(2))


def test_control_period_must_be_positive():
    with pytest.raises(SimOperatorError, match="control_period"):
        SimulatedOperator(PROFILES["careful"], _task(), np.random.default_rng(0), 0.0)


class NoGripHand(PointHand):
    """A hand whose fingers never close (e.g. a filter that rejects every closing command)."""

    def apply(self, u: np.ndarray) -> None:
        super().apply(np.concatenate([u[:6], [0.0]]))


def test_operator_tries_again_when_the_fingers_did_not_close():
    hand = NoGripHand()
    op = SimulatedOperator(PROFILES["careful"], _task(), np.random.default_rng(0), DT)
    for _ in range(round(40.0 / DT)):
        hand.apply(op.act(hand.observe()))
    assert op.regrasps >= 2
    assert op.phase is not OperatorPhase.DONE


def test_operator_gives_up_on_a_stalled_arm_and_tries_another_motion():
    profile = dataclasses.replace(PROFILES["careful"], tremor=0.0, overspeed_rate=0.0)
    hand = PointHand()
    op = SimulatedOperator(profile, _task(), np.random.default_rng(0), DT)
    speeds, ups = [], []
    for _ in range(round(3.0 / DT)):
        u = op.act(hand.observe())
        speeds.append(float(np.linalg.norm(u[:3])))
        ups.append(u[2])
        hand.t += DT  # the arm never moves
    assert op.stalls >= 1
    retry = [k for k, v in enumerate(speeds) if v == pytest.approx(profile.backout_speed)]
    assert len(retry) == round(profile.backout_duration / DT)
    assert retry[0] * DT >= profile.stall_patience
    assert all(ups[k] >= 0.0 for k in retry)


def test_finished_only_after_release():
    _, phases, _, _, op = _drive(PROFILES["careful"], seed=3)
    assert op.finished
    fresh = SimulatedOperator(PROFILES["careful"], _task(), np.random.default_rng(0), DT)
    assert not fresh.finished


def test_the_experiments_profiles_are_the_three_of_table_i():
    assert DEFAULT_PROFILES == ("careful", "aggressive", "grasp_disagreeing")
    assert set(DEFAULT_PROFILES) < set(PROFILES)


def test_profile_tracker_must_be_a_bool():
    with pytest.raises(SimOperatorError, match="tracker=1"):
        dataclasses.replace(PROFILES["careful"], tracker=1)


# ---------------------------------------------------------------- the adaptive operator

#: The approach point of the test task (REACH's goal).
APPROACH = OBJECT + GRASP_OFFSET + np.array([0.0, 0.0, 0.10])
CALM = dataclasses.replace(PROFILES["careful"], tremor=0.0, overspeed_rate=0.0, backout_rate=0.0)


class StillArm(PointHand):
    """An arm that never moves, whatever it is told (a filter rejecting everything with zero)."""

    def __init__(self, start: np.ndarray) -> None:
        super().__init__()
        self.p = np.array(start, dtype=np.float64)

    def apply(self, u: np.ndarray) -> None:
        self.t += DT


class OwnWayArm(StillArm):
    """An arm that goes its own way, 2 cm/s along +y, whatever it is told (a robot fallback)."""

    def apply(self, u: np.ndarray) -> None:
        self.p = self.p + np.array([0.0, 0.02, 0.0]) * DT
        self.t += DT


def _run(op: SimulatedOperator, arm: PointHand, seconds: float):
    times, actions, phases, yielding = [], [], [], []
    for _ in range(round(seconds / DT)):
        obs = arm.observe()
        u = op.act(obs)
        times.append(obs.t)
        actions.append(u)
        phases.append(op.phase)
        yielding.append(op.yielding)
        arm.apply(u)
    return np.array(times), np.array(actions), phases, np.array(yielding)


def _first_change(times: np.ndarray, actions: np.ndarray) -> float:
    changed = np.flatnonzero(np.any(actions[:, :3] != actions[0, :3], axis=1))
    return float(times[changed[0]])


def test_adaptive_operator_keeps_pushing_until_the_patience_window_has_passed_then_yields():
    arm = StillArm(APPROACH + np.array([0.03, 0.0, 0.0]))  # near the sub-goal
    op = SimulatedOperator(CALM, _task(), np.random.default_rng(0), DT, adaptive=True)
    times, actions, *_ = _run(op, arm, 2.5)
    # seen reaction_delay late, judged over stall_patience: not a tick before
    assert _first_change(times, actions) == pytest.approx(CALM.reaction_delay + CALM.stall_patience)
    assert op.yielding
    assert (op.yields, op.retries) == (1, 0)
    np.testing.assert_allclose(np.linalg.norm(actions[-1, :3]), CALM.backout_speed)


def test_adaptive_operator_far_from_the_goal_backs_out_and_retries_with_half_its_yaw():
    profile = dataclasses.replace(CALM, grasp_yaw_offset=0.6)
    arm = StillArm(APPROACH + np.array([-0.2, 0.1, 0.1]))  # far from the sub-goal
    op = SimulatedOperator(profile, _task(), np.random.default_rng(0), DT, adaptive=True)
    times, actions, *_ = _run(op, arm, 2.5)
    change = _first_change(times, actions)
    assert change == pytest.approx(profile.reaction_delay + profile.stall_patience)
    first = int(np.flatnonzero(times == change)[0])
    ticks = round(profile.backout_duration / DT)
    np.testing.assert_allclose(
        actions[first : first + ticks, :3], [[0.0, 0.0, profile.backout_speed]] * ticks
    )
    assert actions[first + ticks + 1, 2] < 0.0  # then down to the approach point again
    assert op.retries == 1
    assert not op.yielding
    # the yaw still to go: 0.6 rad (clamped to the angular limit) before, 0.3 rad after
    assert actions[0, 5] == pytest.approx(profile.max_angular_speed)
    assert actions[-1, 5] == pytest.approx(profile.angular_gain * 0.3)


def test_a_retry_from_the_descent_backs_out_fully_before_the_approach_point_counts_again():
    arm = StillArm(APPROACH)  # reached at once; the descent then goes nowhere
    op = SimulatedOperator(CALM, _task(), np.random.default_rng(0), DT, adaptive=True)
    times, actions, phases, _ = _run(op, arm, 2.5)
    first = int(np.flatnonzero(actions[:, 2] > 0.0)[0])
    assert times[first] == pytest.approx(CALM.reaction_delay + CALM.stall_patience)
    ticks = round(CALM.backout_duration / DT)
    np.testing.assert_allclose(
        actions[first : first + ticks, :3], [[0, 0, CALM.backout_speed]] * ticks
    )
    assert all(ph is OperatorPhase.REACH for ph in phases[first : first + ticks])
    assert phases[first + ticks + 1] is OperatorPhase.DESCEND
    assert op.retries == 1


def test_after_a_retry_the_next_rejection_is_yielded_to_but_never_settled_far_from_the_goal():
    arm = StillArm(APPROACH)  # the descent goes nowhere, 10 cm from its goal
    op = SimulatedOperator(CALM, _task(), np.random.default_rng(0), DT, adaptive=True)
    times, actions, phases, yielding = _run(op, arm, 12.0)
    began = times[np.flatnonzero(yielding)[0]]
    retried = CALM.reaction_delay + CALM.stall_patience
    # the retry, its back-out, then a full window of the descent not followed
    assert began == pytest.approx(retried + CALM.backout_duration + CALM.stall_patience, abs=DT)
    # three failed directions, 10 cm from the goal: not taken as reached, its own way again
    stop = int(np.argmin(np.abs(times - (began + 3 * CALM.stall_patience))))
    assert not yielding[stop]
    np.testing.assert_allclose(actions[stop, :3], [0.0, 0.0, -CALM.max_speed])
    assert OperatorPhase.CLOSE not in phases
    # and, still without progress, the next rejection is yielded to again
    assert (op.retries, op.yields) == (1, 2)


def test_yielding_operator_goes_the_way_the_arm_goes_on_its_own():
    arm = OwnWayArm(APPROACH + np.array([0.03, -0.02, 0.0]))
    op = SimulatedOperator(CALM, _task(), np.random.default_rng(0), DT, adaptive=True)
    times, actions, _, yielding = _run(op, arm, 2.0)
    first = int(np.flatnonzero(yielding)[0])
    assert times[first] == pytest.approx(CALM.reaction_delay + CALM.stall_patience)
    # the arm's own motion, less the part along what the operator asked (-x, +y)
    assert actions[first, 1] > 0.0
    assert abs(actions[first, 2]) < 1e-12
    np.testing.assert_allclose(np.linalg.norm(actions[first, :3]), CALM.backout_speed)
    asked = actions[first - 1, :3]
    assert np.dot(actions[first, :3], asked) < np.dot([0.0, CALM.backout_speed, 0.0], asked)


def test_yielding_operator_takes_a_still_arm_as_there_after_three_failed_directions():
    arm = StillArm(APPROACH + np.array([0.03, 0.0, 0.0]))
    op = SimulatedOperator(CALM, _task(), np.random.default_rng(0), DT, adaptive=True)
    times, actions, phases, _ = _run(op, arm, 8.0)
    moved_on = times[[ph is OperatorPhase.DESCEND for ph in phases]][0]
    # one window to notice, then one window per failed direction; the phase moves a tick later
    expected = CALM.reaction_delay + 4 * CALM.stall_patience + DT
    assert moved_on == pytest.approx(expected, abs=1.5 * DT)
    trials = actions[(times > CALM.reaction_delay + CALM.stall_patience) & (times < moved_on - DT)]
    directions = {tuple(np.round(u[:3], 12)) for u in trials}
    assert len(directions) == 3
    np.testing.assert_allclose(np.linalg.norm(trials[:, :3], axis=1), CALM.backout_speed)


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_adaptive_operator_never_adapts_when_the_arm_follows(name):
    # Without the tracker: its dead band does not pass slow hand motions, which the operator
    # rightly sees as the arm not following. Compared with the operator that never adapts nor
    # gives up on a stall.
    profile = dataclasses.replace(PROFILES[name], tracker=False)
    plain_profile = dataclasses.replace(profile, stall_patience=0.0)
    for seed in range(2):
        op = SimulatedOperator(profile, _task(), np.random.default_rng(seed), DT, adaptive=True)
        _, actions, *_ = _run(op, PointHand(), 40.0)
        plain, *_ = _drive(plain_profile, seed=seed, seconds=40.0)
        assert (op.stalls, op.yields, op.retries) == (0, 0, 0)
        np.testing.assert_array_equal(actions[: len(plain)], plain)


def test_adaptive_operator_is_deterministic_per_seed():
    def trials(seed: int) -> np.ndarray:
        arm = StillArm(APPROACH + np.array([0.03, 0.0, 0.0]))
        op = SimulatedOperator(
            PROFILES["careful"], _task(), np.random.default_rng(seed), DT, adaptive=True
        )
        return _run(op, arm, 6.0)[1]

    np.testing.assert_array_equal(trials(4), trials(4))
    assert not np.allclose(trials(4), trials(5))


# ---------------------------------------------------------------- the hand tracker's jitter


def _jitter_stream(rate_hz: float, seconds: float, seed: int = 0) -> np.ndarray:
    jitter = TrackerJitter(load_tracker_noise(), np.random.default_rng(seed))
    return np.array([jitter.jitter(k / rate_hz) for k in range(round(seconds * rate_hz))])


def _lag1(x: np.ndarray) -> np.ndarray:
    x = x - x.mean(axis=0)
    return np.sum(x[1:] * x[:-1], axis=0) / np.sum(x * x, axis=0)


def test_tracker_jitter_has_the_measured_std_and_lag1_correlation_on_every_axis():
    """Over 60 000 frames at the tracker's 30 Hz, within 5 standard errors of an AR(1) estimate:
    std relative sqrt((1 + rho^2) / (2 N (1 - rho^2))), lag-1 sqrt((1 - rho^2) / N)."""
    measured = load_tracker_noise()
    raw = measured.sensor_noise.raw
    x = _jitter_stream(measured.rate_hz, 2000.0)
    n = len(x)
    std, rho = np.array(raw.std), np.array(raw.lag1_correlation())
    se_std = std * np.sqrt((1 + rho**2) / (2 * n * (1 - rho**2)))
    se_rho = np.sqrt((1 - rho**2) / n)
    for i, axis in enumerate(AXES):
        assert abs(x[:, i].std() - std[i]) < 5 * se_std[i], axis
        assert abs(_lag1(x)[i] - rho[i]) < 5 * se_rho[i], axis
    assert np.all(_lag1(x) < 0.0)  # a differentiated pose, unlike the tremor


def test_tracker_jitter_is_the_newest_frames_at_any_control_rate():
    rho = np.array(load_tracker_noise().sensor_noise.raw.lag1_correlation())
    slow = _jitter_stream(10.0, 6000.0)  # three tracker frames per tick
    np.testing.assert_allclose(_lag1(slow), rho**3, atol=5 * np.sqrt(1.0 / len(slow)))
    fast = _jitter_stream(60.0, 20.0)  # each tracker frame held for two ticks
    np.testing.assert_array_equal(fast[0::2], fast[1::2])


def test_tracker_jitter_refuses_a_lag1_correlation_of_one():
    measured = load_tracker_noise()
    flat = JitterStats(*(getattr(measured.sensor_noise.raw, f) for f in ("std", "rms")),
                       step_std=(0.0,) * 7, step_rms=(0.0,) * 7, zero_share=(0.0,) * 7)  # fmt: skip
    noise = dataclasses.replace(
        measured, sensor_noise=dataclasses.replace(measured.sensor_noise, raw=flat)
    )
    with pytest.raises(SimOperatorError, match=r"lag-1 correlations \[1\.0"):
        TrackerJitter(noise, np.random.default_rng(0))


def test_tracker_jitter_publishes_through_the_trackers_dead_band_and_limits():
    jitter = TrackerJitter(load_tracker_noise(), np.random.default_rng(0))
    shaping = TwistShaping()
    u = np.array([0.004, -0.03, 0.0, 0.2, 0.0, -0.04, -0.04])
    expected = np.concatenate(
        [dead_band(u[:3], shaping.dead_band_linear), dead_band(u[3:6], shaping.dead_band_angular),
         dead_band(u[6:], shaping.dead_band_gripper)]
    )  # fmt: skip
    np.testing.assert_allclose(jitter.publish(u), expected)
    fast = jitter.publish(np.array([1.0, 0.0, 0.0, 0.0, 0.0, 5.0, 1.0]))
    np.testing.assert_allclose(
        fast, [shaping.max_linear_speed, 0, 0, 0, 0, shaping.max_angular_speed,
               shaping.max_gripper_speed]
    )  # fmt: skip


def test_tracker_jitter_publishes_through_a_given_shaping():
    jitter = TrackerJitter(
        load_tracker_noise(), np.random.default_rng(0), TwistShaping(0.0, 0.0, 0.0, 0.1, 0.2, 0.01)
    )
    out = jitter.publish(np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.3, -0.5]))
    np.testing.assert_allclose(out, [0.1, 0.0, 0.0, 0.0, 0.0, 0.2, -0.01])


def test_a_still_tracker_noise_operator_publishes_the_jitter_through_the_dead_band():
    measured = load_tracker_noise()
    dt = 1.0 / measured.rate_hz
    # held exactly at its approach point, aligned, open: the intended command is zero
    profile = dataclasses.replace(PROFILES["tracker_noise"], position_tolerance=0.0)
    rng = np.random.default_rng(7)
    op = SimulatedOperator(profile, _task(), rng, dt)
    twin = TrackerJitter(measured, np.random.default_rng(7).spawn(1)[0])
    out, expected = [], []
    for k in range(3000):
        t = k * dt
        out.append(op.act(OperatorObservation(t, APPROACH, DOWN, 0.08, OBJECT, BIN)))
        expected.append(twin.publish(twin.jitter(t)))
    out = np.array(out)
    np.testing.assert_array_equal(out, np.array(expected))
    assert op.phase is OperatorPhase.REACH
    # the measured jitter of vy and vz lies deep inside the dead band: never published
    assert measured.sensor_noise.dead_band_share[1:3] == (1.0, 1.0)
    np.testing.assert_array_equal(out[:, 1:3], 0.0)
    assert np.count_nonzero(out[:, 0]) > 0
