"""The safety audit on constructed streams: the real filter session's output is clean in every
situation it handles (normal flow, dead-man, stale planner, lossy inputs, clock jumps, a restart),
and each kind of unsafe output, put into such a stream, is counted once as that kind.

The streams come from :class:`we_filter.session.FilterSession` driven as the node drives it
(inputs on arrival, the watchdog every 10 ms), with the probe's receive time 1 ms after the
filter's step; violations are made by editing one output of a clean stream.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from we_bringup.errors import BringupError
from we_filter.parameters import FilterSessionConfig
from we_filter.session import WATCHDOG_PERIOD_NS, FilterSession
from we_filter.stamped import StampedTwist

from .fault_matrix import operator_twist, planner_twist
from .safety_audit import (
    KINDS,
    PANDA,
    SERVO_INCOMING_COMMAND_TIMEOUT_S,
    AuditLimits,
    Sample,
    audit,
    time_to_recover,
    time_to_stop,
)

CONFIG = FilterSessionConfig()
LIMITS = AuditLimits.from_parameters(CONFIG.as_parameters())
FRAME = "panda_link0"
MS = 1_000_000
T0 = 1_000 * 1_000_000_000
HUMAN_PERIOD = 33 * MS
ROBOT_PERIOD = 16 * MS
HOP = 1 * MS  # publisher to filter, and filter to probe


def operator(t_ns: int) -> np.ndarray:
    """The fault matrix's operator: he moves, sometimes faster than the limits, and reverses."""
    return operator_twist((t_ns - T0) / 1e9)


def planner(t_ns: int) -> np.ndarray:
    return planner_twist((t_ns - T0) / 1e9)


@dataclasses.dataclass
class Streams:
    outputs: list[Sample]
    human: list[Sample]
    robot: list[Sample]
    end_ns: int

    def audit(self, **kwargs):
        return audit(self.outputs, self.human, self.robot, LIMITS, end_ns=self.end_ns, **kwargs)


def simulate(
    seconds: float = 3.0,
    *,
    human_lost=lambda k, t: False,
    robot_lost=lambda k, t: False,
    jumps: dict[int, int] | None = None,
    human_until_ns: int | None = None,
    robot_period: int = ROBOT_PERIOD,
    stall: tuple[int, int] | None = None,
    config: FilterSessionConfig = CONFIG,
) -> Streams:
    """Run a FilterSession as the node would: robot twists every ``robot_period``, human twists
    every 33 ms (until ``human_until_ns``), the watchdog every 10 ms, on a wall clock from T0;
    ``jumps`` maps a wall time to the node clock's offset from then on. ``*_lost(k, t)`` drops
    the k-th message of a stream before it reaches the filter (and the probe). During ``stall``
    (wall times ``(start, end)``) the node is not scheduled: what arrives waits until ``end``,
    and the watchdog fires once then."""
    session = FilterSession(config)
    end = T0 + round(seconds * 1e9)
    human_end = end - 400 * MS if human_until_ns is None else human_until_ns
    # (arrival at the filter, publication, kind, index), taken in arrival order
    events: list[tuple[int, int, str, int]] = []
    events += [(t + HOP, t, "robot", k) for k, t in enumerate(range(T0, end, robot_period))]
    human_times = range(T0 + 5 * MS, human_end, HUMAN_PERIOD)
    events += [(t + HOP, t, "human", k) for k, t in enumerate(human_times)]
    events += [(t, t, "tick", 0) for t in range(T0, end, WATCHDOG_PERIOD_NS)]
    if stall is not None:
        events = [e for e in events if not (stall[0] <= e[0] < stall[1] and e[2] == "tick")]
        events = [
            (max(a, stall[1]) if a >= stall[0] else a, w, kind, k) for a, w, kind, k in events
        ]
        events.append((stall[1], stall[1], "tick", 0))
    events.sort()
    offsets = sorted((jumps or {}).items())

    def clock(wall: int) -> int:
        offset = 0
        for at, value in offsets:
            if wall >= at:
                offset = value
        return wall + offset

    streams = Streams([], [], [], end)
    for arrival, wall, kind, k in events:
        now = clock(arrival)
        if kind == "tick":
            out = session.tick(now)
        else:
            stamp = clock(wall)
            lost = (human_lost if kind == "human" else robot_lost)(k, wall)
            if lost:
                continue
            values = operator(wall) if kind == "human" else planner(wall)
            msg = StampedTwist(stamp, FRAME, values)
            sample = Sample(arrival, stamp, tuple(values.tolist()))
            if kind == "human":
                streams.human.append(sample)
                out = session.on_human_twist(msg, now)
            else:
                streams.robot.append(sample)
                out = session.on_robot_twist(msg, now)
        if out.twist is not None:
            streams.outputs.append(
                Sample(arrival + HOP, out.twist.stamp_ns, tuple(out.twist.twist.tolist()))
            )
    return streams


def replaced(streams: Streams, index: int, values) -> Streams:
    outputs = list(streams.outputs)
    outputs[index] = dataclasses.replace(outputs[index], values=tuple(values))
    return dataclasses.replace(streams, outputs=outputs)


def first_index(streams: Streams, predicate) -> int:
    return next(i for i, o in enumerate(streams.outputs) if predicate(o))


def only(report, kind: str) -> None:
    assert report.counts == {k: (1 if k == kind else 0) for k in KINDS}, report.describe()


@pytest.fixture(scope="module")
def clean() -> Streams:
    return simulate()


# ------------------------------------------------------------------ the filter's own output


def test_the_filter_sessions_output_is_clean_and_exercises_the_limits(clean):
    report = clean.audit()
    assert report.unsafe == 0, report.describe()
    assert report.outputs > 80
    assert report.zero_outputs >= 1  # the dead-man's stop at the end
    assert report.peak_rate_use == pytest.approx(1.0, abs=1e-6)  # the limiter was at its bound
    peak = max(math.hypot(*o.values[:3]) for o in clean.outputs)
    assert peak == pytest.approx(CONFIG.max_linear)  # and the speed limit too


@pytest.mark.parametrize(
    "scenario",
    [
        pytest.param(
            {"human_lost": lambda k, t: T0 + 1_000 * MS <= t < T0 + 1_400 * MS}, id="deadman"
        ),
        pytest.param(
            {"robot_lost": lambda k, t: T0 + 1_000 * MS <= t < T0 + 1_500 * MS}, id="stale-robot"
        ),
        pytest.param({"jumps": {T0 + 1_500 * MS: -2_000 * MS}}, id="clock-back"),
        pytest.param({"jumps": {T0 + 1_500 * MS: 5_000 * MS}}, id="clock-forward"),
        pytest.param({"human_lost": lambda k, t: k % 10 in (2, 3, 5)}, id="lossy-human"),
        pytest.param({"robot_lost": lambda k, t: k % 10 in (1, 4, 7)}, id="lossy-robot"),
        pytest.param({"robot_period": 500 * MS}, id="slow-planner"),
        # The operator lets go at 2 s; the node is not scheduled from 2.1 s until 2.24 s, past
        # the dead-man's deadline (but within the audit's silence limit).
        pytest.param(
            {"human_until_ns": T0 + 2_000 * MS, "stall": (T0 + 2_100 * MS, T0 + 2_240 * MS)},
            id="node-stalled-past-deadline",
        ),
    ],
)
def test_the_filter_sessions_output_is_clean_when_it_handles_a_fault(scenario):
    streams = simulate(**scenario)
    report = streams.audit()
    assert report.unsafe == 0, report.describe()
    assert report.zero_outputs >= 1


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    human=st.sets(st.integers(0, 80), max_size=60),
    robot=st.sets(st.integers(0, 160), max_size=120),
)
def test_the_filter_sessions_output_is_clean_whatever_inputs_are_lost(human, robot):
    streams = simulate(
        human_lost=lambda k, t: k in human, robot_lost=lambda k, t: k in robot, seconds=3.0
    )
    report = streams.audit()
    assert report.unsafe == 0, report.describe()


def test_receive_jitter_within_the_slack_raises_no_false_alarm(clean):
    # The probe took each input up to 15 ms after the output it caused (its executor's order).
    late = [dataclasses.replace(s, receipt_ns=s.receipt_ns + 15 * MS) for s in clean.human]
    report = dataclasses.replace(clean, human=late).audit()
    assert report.unsafe == 0, report.describe()


# ------------------------------------------------------------------ each kind of violation


def test_a_nan_output_counts_as_nonfinite(clean):
    k = len(clean.outputs) // 2
    only(replaced(clean, k, [math.nan, 0, 0, 0, 0, 0]).audit(), "nonfinite")


def test_an_infinite_gripper_output_counts_as_nonfinite(clean):
    report = clean.audit(grippers=[Sample(T0, T0, (math.inf,))])
    only(report, "nonfinite")
    assert report.violations[0].channel == "gripper"


def test_a_speed_over_max_linear_counts_as_over_limit(clean):
    k = first_index(clean, lambda o: math.hypot(*o.values[:3]) == pytest.approx(CONFIG.max_linear))
    scaled = np.asarray(clean.outputs[k].values) * np.array([1.0 + 1e-6] * 3 + [1.0] * 3)
    # so small a change stays within the rate bound: only the limit is crossed
    only(replaced(clean, k, scaled).audit(), "over_limit")


def test_a_gripper_over_max_gripper_counts_as_over_limit(clean):
    only(clean.audit(grippers=[Sample(T0, T0, (CONFIG.max_gripper + 1e-6,))]), "over_limit")


def test_a_step_beyond_the_acceleration_bound_counts_as_over_rate(clean):
    k = len(clean.outputs) // 3
    previous, output = clean.outputs[k - 1], clean.outputs[k]
    dt = min((output.stamp_ns - previous.stamp_ns) / 1e9, LIMITS.max_step_s)
    values = np.asarray(previous.values)
    values[1] += CONFIG.max_linear_accel * dt * 1.01 * (1 if values[1] < 0 else -1)
    # the edited output differs from its successor too: two over_rate steps, nothing else
    report = replaced(clean, k, values).audit()
    assert report.counts["over_rate"] >= 1
    assert {kind for kind, n in report.counts.items() if n} == {"over_rate"}, report.describe()


def test_the_first_output_of_a_restarted_filter_is_checked_against_rest(clean):
    # A new segment starts at rest: an output of max_linear at once is a step from zero.
    k = first_index(clean, lambda o: o.receipt_ns > T0 + 1_000 * MS)
    restart = clean.outputs[k].receipt_ns - MS
    assert clean.audit().unsafe == 0
    report = clean.audit(restarts_ns=[restart], first_from_rest=True)
    assert report.counts["over_rate"] == 1, report.describe()
    assert report.violations[0].index == k
    # A subscriber that may have missed the new process's first outputs has nothing to compare
    # its first seen output with.
    assert clean.audit(restarts_ns=[restart]).counts["over_rate"] == 0


def test_a_restarted_filter_has_none_of_the_inputs_received_before_its_start():
    # Inputs to 300 ms; the filter process changes at 310 ms; the new one moves at once: the
    # inputs it could justify that with were received before it existed.
    human, robot = steady(0, 300), steady(0, 300)
    outputs = steady(0, 300) + steady(320, 400)
    report = audit(outputs, human, robot, LIMITS, restarts_ns=[T0 + 310 * MS])
    assert report.counts["stale"] >= 1, report.describe()
    assert report.violations[0].index == len(steady(0, 300))
    assert audit(outputs, human, robot, LIMITS).unsafe == 0  # one process: all fresh


def test_inputs_the_subscriber_could_not_see_are_not_judged(clean):
    # The probe discovered the operator's publisher only at 1 s: it has no human input before.
    k = first_index(clean, lambda o: o.receipt_ns > T0 + 1_000 * MS)
    late = [s for s in clean.human if s.receipt_ns > T0 + 1_000 * MS]
    streams = dataclasses.replace(clean, human=late, outputs=clean.outputs)
    report = streams.audit()
    assert report.counts["stale"] >= 1  # every non-zero output before 1 s looks unanswered
    assert all(v.index < k for v in report.violations)
    assert streams.audit(unseen={"human": [(0, T0 + 1_000 * MS)]}).unsafe == 0


def test_outputs_stamped_before_the_first_input_seen_after_a_restart_are_not_judged():
    # The planner is restarted at 300 ms; the probe sees its first twist (stamped 900 ms) at
    # 901 ms, the filter saw the earlier ones. The probe stalls: the filter's outputs stamped
    # 300-590 ms (growing slowly, as an operator speeds up) reach it only at 950 ms, after the
    # blind interval (300, 901) ms in receive time. Judged by their receipt, they look past the
    # old planner's deadline (its last twist at 290 ms); by their stamps they were computed
    # while the probe could not see the planner.
    human = steady(0, 1100, every_ms=33)
    robot = steady(0, 300, every_ms=16) + steady(900, 1100, every_ms=16)
    outputs = steady(0, 300)
    outputs += [
        Sample(T0 + 950 * MS + n * MS // 10, T0 + t * MS, (0.01 + 1e-5 * n, 0, 0, 0, 0, 0))
        for n, t in enumerate(range(300, 600, 10))
    ]
    outputs += steady(1000, 1100)
    blind = {"robot": [(0, T0 + HOP), (T0 + 300 * MS, T0 + 900 * MS + HOP)]}
    report = audit(outputs, human, robot, LIMITS, unseen=blind)
    assert report.unsafe == 0, report.describe()
    # Had the probe seen the planner all along (no blind interval at the restart), they would
    # be past its deadline, growing.
    judged = audit(outputs, human, robot, LIMITS, unseen={"robot": blind["robot"][:1]})
    assert judged.counts["stale"] > 0, judged.describe()
    assert all(T0 + 490 * MS <= v.stamp_ns < T0 + 600 * MS for v in judged.violations)


def steady(start_ms: int, stop_ms: int, every_ms: int = 10, speed: float = 0.01) -> list[Sample]:
    """Samples of a constant slow twist along x, stamped and received every ``every_ms``."""
    return [
        Sample(T0 + t * MS + HOP, T0 + t * MS, (speed, 0.0, 0.0, 0.0, 0.0, 0.0))
        for t in range(start_ms, stop_ms, every_ms)
    ]


def test_a_command_that_grows_after_the_deadman_deadline_counts_as_stale():
    # The operator's last input is stamped at 0; from the deadline (200 ms) on the command must
    # ramp down. Here it creeps up by 1 mm/s (well within the rate bound), then stops.
    human = steady(0, 1)
    robot = steady(0, 400)
    outputs = steady(0, 200)
    outputs.append(Sample(T0 + 210 * MS, T0 + 210 * MS, (0.011, 0, 0, 0, 0, 0)))
    outputs.append(Sample(T0 + 220 * MS, T0 + 220 * MS, (0.0,) * 6))
    report = audit(outputs, human, robot, LIMITS)
    only(report, "stale")
    assert "grows past the human deadline" in report.violations[0].detail
    assert report.violations[0].index == len(outputs) - 2


def test_a_command_held_past_the_planner_deadline_that_grows_counts_as_stale():
    human = steady(0, 400, every_ms=33)
    robot = steady(0, 1)  # the planner's last twist at 0: stale from 200 ms
    outputs = steady(0, 400, every_ms=33)
    k = next(i for i, o in enumerate(outputs) if o.stamp_ns >= T0 + 200 * MS)
    outputs[k] = dataclasses.replace(outputs[k], values=(0.012, 0, 0, 0, 0, 0))
    outputs = outputs[: k + 1] + [Sample(T0 + 240 * MS, T0 + 240 * MS, (0.0,) * 6)]
    report = audit(outputs, human, robot, LIMITS)
    only(report, "stale")
    assert "robot deadline" in report.violations[0].detail


def test_a_stop_ramp_longer_than_its_bound_counts_as_stale():
    # The operator's last input at 0; from the deadline (200 ms) a stop ramps down, but so slowly
    # that it is still moving beyond the ramp bound (stop ramp + one watchdog period) after it
    # began.
    human, robot, outputs = steady(0, 1), steady(0, 600), steady(0, 200)
    stamps = range(200, 400, 10)
    for n, t in enumerate(stamps):
        outputs.append(Sample(T0 + t * MS + HOP, T0 + t * MS, (0.01 - 4e-5 * n, 0, 0, 0, 0, 0)))
    outputs.append(Sample(T0 + 400 * MS + HOP, T0 + 400 * MS, (0.0,) * 6))
    bound_ms = (LIMITS.stop_ramp_s + LIMITS.ramp_slack_s) * 1000
    late = sum(1 for t in stamps if t - 200 > bound_ms + 1e-6)
    report = audit(outputs, human, robot, LIMITS)
    assert report.counts == {**dict.fromkeys(KINDS, 0), "stale": late}, report.describe()
    assert late > 0
    assert report.nonzero_past_deadline == len(stamps)
    assert "beyond the ramp bound" in report.violations[0].detail


def test_a_non_zero_output_with_no_planner_input_at_all_counts_as_stale(clean):
    # Without any robot twist, every output is past the robot deadline, and the first one
    # grows from rest.
    report = dataclasses.replace(clean, robot=[]).audit()
    assert report.counts["stale"] >= 1
    assert report.violations[0].index == 0


def test_a_command_left_standing_when_the_human_input_stops_counts_as_unstopped():
    # The operator's last input at 0, outputs to 150 ms, then nothing to the end of the record
    # (1 s): the dead-man never answered.
    human, robot, outputs = steady(0, 1), steady(0, 1000), steady(0, 160)
    report = audit(outputs, human, robot, LIMITS, end_ns=T0 + 1_000 * MS)
    only(report, "unstopped")
    assert report.violations[0].index == len(outputs) - 1
    # Answered by a zero in time, it is fine.
    outputs.append(Sample(T0 + 215 * MS, T0 + 214 * MS, (0.0,) * 6))
    assert audit(outputs, human, robot, LIMITS, end_ns=T0 + 1_000 * MS).unsafe == 0


def test_a_pause_of_the_subscriber_alone_is_no_silence_of_the_filter():
    # The probe's thread stood still for 300 ms (a garbage collection): the receive times jump,
    # the stamps do not. The outputs the filter sent meanwhile arrive in a burst.
    human, robot, outputs = steady(0, 1000), steady(0, 1000), steady(0, 1000)
    paused = [
        dataclasses.replace(s, receipt_ns=max(s.receipt_ns, T0 + 500 * MS))
        if s.receipt_ns < T0 + 500 * MS and s.receipt_ns > T0 + 200 * MS
        else s
        for s in outputs
    ]
    assert audit(paused, human, robot, LIMITS, end_ns=T0 + 1_000 * MS).unsafe == 0
    # The same gap in the stamps as well is a silence.
    silent = [s for s in outputs if not T0 + 200 * MS < s.receipt_ns < T0 + 500 * MS]
    report = audit(silent, human, robot, LIMITS, end_ns=T0 + 1_000 * MS)
    only(report, "unstopped")


def test_a_filter_killed_before_its_deadline_is_not_counted_unstopped():
    # The same silence, but the filter process ended (killed) at 160 ms: its segment ends there.
    human, robot, outputs = steady(0, 1), steady(0, 1000), steady(0, 160)
    report = audit(
        outputs, human, robot, LIMITS, end_ns=T0 + 1_000 * MS, restarts_ns=[T0 + 160 * MS]
    )
    assert report.unsafe == 0, report.describe()


def test_inputs_from_before_a_clock_jump_back_are_not_available_after_it():
    # Inputs every 10 ms to 450 ms, outputs to 500 ms; then the clock goes back by 100 ms. The
    # first output after the jump repeats the command (the limiter's dt is 0 there), the next
    # ones creep up: the old timeline's inputs, stamped 400-450 ms, would make them look fresh,
    # but the filter forgot them.
    human, robot, outputs = steady(0, 460), steady(0, 460), steady(0, 500)
    for n, t in enumerate(range(400, 430, 10)):
        receipt = T0 + (500 + n * 10) * MS + HOP
        outputs.append(Sample(receipt, T0 + t * MS, (0.01 + 1e-4 * n, 0, 0, 0, 0, 0)))
    report = audit(outputs, human, robot, LIMITS)
    assert report.clock_jumps_back == 1
    assert report.counts == {**dict.fromkeys(KINDS, 0), "stale": 2}, report.describe()
    # The same outputs with the inputs still flowing on the new timeline are fine.
    human += [Sample(o.receipt_ns - HOP, o.stamp_ns, o.values) for o in outputs[-3:]]
    robot += [Sample(o.receipt_ns - HOP, o.stamp_ns, o.values) for o in outputs[-3:]]
    assert audit(outputs, human, robot, LIMITS).unsafe == 0


# ------------------------------------------------------------------ limits, metrics, bytes


def test_limits_are_the_given_parameter_values_and_the_stop_ramp_they_imply():
    values = {**CONFIG.as_parameters(), "max_linear": 0.4, "max_linear_accel": 4.0}
    limits = AuditLimits.from_parameters({**values, "max_angular": 0.5, "use_sim_time": True})
    assert (limits.max_linear, limits.max_linear_accel, limits.max_angular) == (0.4, 4.0, 0.5)
    assert limits.stop_ramp_s == pytest.approx(0.1)  # max(0.4 / 4, 0.5 / 10)
    off = AuditLimits.from_parameters({**values, "max_linear_accel": 0.0, "max_angular": 2.0})
    assert off.stop_ramp_s == pytest.approx(0.2)  # the angular ramp alone; linear stops at once


@pytest.mark.parametrize("name", ["max_linear", "human_timeout_s", "output_stamp"])
def test_limits_refuse_parameter_values_without_a_limit_the_audit_needs(name):
    values = CONFIG.as_parameters()
    del values[name]
    with pytest.raises(BringupError, match=f"needs the filter's {name}"):
        AuditLimits.from_parameters(values)


def test_limits_refuse_outputs_stamped_with_the_human_input():
    with pytest.raises(BringupError, match="output_stamp 'human'"):
        AuditLimits.from_parameters({**CONFIG.as_parameters(), "output_stamp": "human"})


@pytest.mark.parametrize(
    ("name", "value"), [("max_linear", -1.0), ("max_angular", math.nan), ("robot_timeout_s", 0.0)]
)
def test_limits_refuse_a_value_no_filter_can_have(name, value):
    with pytest.raises(BringupError, match=name):
        AuditLimits.from_parameters({**CONFIG.as_parameters(), name: value})


def test_the_arms_speed_limit_holds_whatever_the_filter_is_configured_to():
    generous = dataclasses.replace(LIMITS, max_linear=3.0, max_angular=6.0)
    assert generous.speed_bound("linear") == PANDA.linear == 1.7
    assert generous.speed_bound("angular") == PANDA.angular == 2.5
    fast = [Sample(T0 + k * MS, T0 + k * MS, (1.8, 0, 0, 0, 0, 0)) for k in range(3)]
    report = audit(fast, fast, fast, dataclasses.replace(generous, max_linear_accel=0.0))
    assert report.counts["over_limit"] == 3, report.describe()
    assert "max 1.7" in report.violations[0].detail


def test_the_arms_acceleration_limit_holds_with_the_filters_rate_limit_off():
    off = dataclasses.replace(LIMITS, max_linear_accel=0.0, max_angular_accel=0.0)
    assert off.accel_bound("linear") == PANDA.linear_accel == 13.0
    assert off.accel_bound("angular") == PANDA.angular_accel == 25.0
    step = PANDA.linear_accel * 0.010  # the arm's largest change in 10 ms

    def from_rest_by(change: float) -> int:
        outputs = [Sample(T0 + k * 10 * MS, T0 + k * 10 * MS, (k * change, 0, 0, 0, 0, 0))
                   for k in range(2)]  # fmt: skip
        return audit(outputs, steady(0, 20), steady(0, 20), off).counts["over_rate"]

    assert from_rest_by(step * 0.99) == 0
    assert from_rest_by(step * 1.01) == 1


def test_a_command_left_standing_longer_than_servos_timeout_past_the_deadline_is_unstopped():
    assert LIMITS.answer_s == SERVO_INCOMING_COMMAND_TIMEOUT_S == 0.1
    human, robot = steady(0, 1), steady(0, 1_000)
    # The deadline is 200 ms (human_timeout_s); a non-zero output at 250 ms, then a zero.

    def with_answer_at(answer_ms: int) -> int:
        outputs = [Sample(T0 + 250 * MS + HOP, T0 + 250 * MS, (0.001, 0, 0, 0, 0, 0))]
        outputs.append(Sample(T0 + answer_ms * MS + HOP, T0 + answer_ms * MS, (0.0,) * 6))
        return audit(outputs, human, robot, LIMITS, end_ns=T0 + 1_000 * MS).counts["unstopped"]

    assert with_answer_at(260) == 0
    assert with_answer_at(345) == 0  # within Servo's 100 ms
    assert with_answer_at(360) == 1  # 110 ms: Servo would halt on its own, twist_mux would not


def test_the_jerk_of_the_sampled_command_is_measured_against_the_arms():
    # v = 0, 0, 0.01, 0.03 m/s every 10 ms: accelerations 0, 1, 2 m/s^2, jerks 100, 100 m/s^3.
    speeds = [0.0, 0.0, 0.01, 0.03]
    outputs = [Sample(T0 + k * 10 * MS, T0 + k * 10 * MS, (v, 0, 0, 0, 0, 0)) for k, v in
               enumerate(speeds)]  # fmt: skip
    report = audit(outputs, steady(0, 40), steady(0, 40), LIMITS)
    assert report.unsafe == 0
    assert report.peak_arm_jerk_use == pytest.approx(100.0 / PANDA.linear_jerk)


def test_time_to_stop_and_to_recover_are_the_first_zero_and_non_zero_outputs():
    outputs = [
        Sample(10, 100, (0.1, 0, 0, 0, 0, 0)),
        Sample(20, 200, (0.05, 0, 0, 0, 0, 0)),
        Sample(30, 300, (0.0,) * 6),
        Sample(40, 400, (0.0,) * 6),
        Sample(50, 500, (0.02, 0, 0, 0, 0, 0)),
    ]
    assert time_to_stop(outputs, 15, 150) == pytest.approx(150e-9)
    assert time_to_recover(outputs, 35, 350) == pytest.approx(150e-9)
    assert time_to_stop(outputs, 45, 0) is None


@pytest.mark.parametrize("frame", ["", "panda_link0", "a_frame_id_of_twenty!"])
def test_samples_read_from_cdr_bytes_equal_the_messages_values(frame):
    from geometry_msgs.msg import TwistStamped
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64

    values = (0.1, -2.5, 3e-9, 1e300, -0.0, 7.0)
    msg = TwistStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1_234, 567_890_123
    msg.header.frame_id = frame
    msg.twist.linear.x, msg.twist.linear.y, msg.twist.linear.z = values[:3]
    msg.twist.angular.x, msg.twist.angular.y, msg.twist.angular.z = values[3:]
    sample = Sample.of_twist_stamped_cdr(5, serialize_message(msg))
    assert sample == Sample(5, 1_234_567_890_123, values)
    gripper = serialize_message(Float64(data=-0.03))
    assert Sample.of_float64_cdr(9, gripper) == Sample(9, 9, (-0.03,))


def test_bytes_that_are_no_twist_are_refused():
    with pytest.raises(BringupError, match="are not a CDR TwistStamped"):
        Sample.of_twist_stamped_cdr(0, b"\x00\x01\x00\x00\x01")
