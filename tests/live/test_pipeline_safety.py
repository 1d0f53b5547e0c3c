"""Killing and restarting pipeline processes: the filter's dead-man and stale-planner stops, and
filtering resumes after a restart.

Each module-scoped fixture does one step on the module's pipeline and returns what the probe
saw; the tests assert on that. The steps run in a fixed order whatever the tests asked for:
the hand tracker is killed (SIGKILL) and restarted, then the planner is, then everything gets
SIGINT. Times compared with node stamps are the nodes' clocks (the system clock, no sim time).
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import pytest
from we_filter.output_state import FINAL_ZEROS
from we_filter.we_filter_node import WATCHDOG_PERIOD_S

from .harness.fault_matrix import parameters_of
from .live_support import (
    LivePipeline,
    Received,
    filter_parameters,
    is_zero_twist,
    twist_values,
)

STOP_MARGIN_S = 0.05  # the 10 ms watchdog period, plus scheduling on a loaded 2-core machine
SILENCE_S = 1.0  # after the dead-man's zero, nothing more for at least this long
STEADY_S = 1.0  # the pipeline flows this long before a process is killed
OBSERVE_TIMEOUT_S = 5.0
RESTART_TIMEOUT_S = 60.0  # process start-up (MediaPipe, imports) and DDS discovery
# From the restart to the filter's first real step with the new process: measured 3-4 s on 2 cores
# (interpreter and imports, MediaPipe or the planner's start-up, DDS discovery). Of that, from
# the restarted node's first message (as the probe sees it) to that step, i.e. the filter's
# discovery of the new publisher: 0-1 s measured, 1-3 s seen before. Both bounds leave a margin
# of about 3x for a loaded machine.
RESTART_BOUND_S = 15.0
RESUME_BOUND_S = 6.0
NS = 1_000_000_000


def deadman_stop_bound_s(filter_params: Mapping[str, Any]) -> float:
    """Latest time (s after the last human twist's stamp) at which the filter's final zero
    twist may be stamped when the operator's input stops.

    The stop ends at the dead-man deadline, ``human_timeout_s`` after the last human input's
    stamp (the frame's read time): with the output limiter on (the default) the watchdog begins
    the ramp early enough for its final zero to come by then; with it off, the watchdog sends
    one zero at the deadline. Either way the zero is due by ``human_timeout_s``, and comes from a
    watchdog tick (every ``WATCHDOG_PERIOD_S``, 10 ms) at most one period late if the node was
    not scheduled in time; ``STOP_MARGIN_S`` (50 ms) covers that period and the scheduling of a
    loaded machine.
    """
    assert WATCHDOG_PERIOD_S < STOP_MARGIN_S
    return float(filter_params["human_timeout_s"]) + STOP_MARGIN_S


def stale_planner_bound_s(filter_params: Mapping[str, Any], human_period_s: float) -> float:
    """Latest time (s after the last robot twist's stamp) at which the filter's first zero twist
    may be stamped when the planner stops.

    With the output limiter on (the default) the watchdog anticipates the robot input's deadline
    as it does the dead-man's: the ramp ends by ``robot_timeout_s`` after the last robot stamp,
    whatever the human input's rate, so the human period does not matter (``STOP_MARGIN_S`` for
    the scheduling, as above). With it off the robot input's age is checked only when the filter
    steps, at each human twist: the first step after the deadline publishes zero, at most one
    human period (the tracker's ``source_rate_hz``) after it.
    """
    config = _filter_config(filter_params)
    period_s = 0.0 if config.rate_limits.enabled else human_period_s
    return float(filter_params["robot_timeout_s"]) + period_s + STOP_MARGIN_S


def _filter_config(filter_params: Mapping[str, Any]):
    from we_filter.parameters import PARAMETERS, FilterSessionConfig

    known = {spec.name for spec in PARAMETERS}
    return FilterSessionConfig.from_parameters(
        {k: v for k, v in filter_params.items() if k in known}
    )


@dataclass(frozen=True)
class StopSeen:
    last_input: Received  # the last message of the killed node
    outputs_after: list[Received]  # filtered twists received after it, by stamp
    deadline_ns: int  # the last input's stamp + its timeout
    real_steps_after: int  # filter_debug messages received after the deadline (+ 20 ms)
    killed_status: int
    watched_until_ns: int


@dataclass(frozen=True)
class RestartSeen:
    started_ns: int
    first_input: Received | None  # the restarted node's first message
    first_step_ns: int | None  # the filter's first real step (filter_debug) after that


def _kill_and_watch(
    pipeline: LivePipeline,
    label: str,
    input_topic: str,
    timeout_s: float,
    until: Any,
) -> StopSeen:
    probe = pipeline.probe
    pipeline.wait_flowing()
    time.sleep(STEADY_S)
    status = pipeline.group.kill(label)
    inputs = probe.messages(input_topic)
    assert inputs, f"no {input_topic} before {label} was killed"
    last = max(inputs, key=lambda r: r.stamp_ns)
    deadline = last.stamp_ns + int(timeout_s * NS)
    probe.wait_until(lambda: until(probe, last, deadline), OBSERVE_TIMEOUT_S)
    watched_until = time.time_ns()
    outputs = probe.messages("filtered_twist", last.t_ns)
    steps = probe.messages("filter_debug", deadline + 20_000_000)
    return StopSeen(
        last,
        sorted(outputs, key=lambda r: r.stamp_ns),
        deadline,
        len(steps),
        status,
        watched_until,
    )


def _restart_and_watch(pipeline: LivePipeline, label: str, input_topic: str) -> RestartSeen:
    probe = pipeline.probe
    started = time.time_ns()
    pipeline.group.restart(label)
    probe.wait_until(lambda: probe.messages(input_topic, started), RESTART_TIMEOUT_S)
    inputs = probe.messages(input_topic, started)
    if not inputs:
        return RestartSeen(started, None, None)
    first = inputs[0]
    probe.wait_until(
        lambda: probe.messages("filter_debug", first.t_ns), RESUME_BOUND_S + RESTART_TIMEOUT_S
    )
    steps = probe.messages("filter_debug", first.t_ns)
    return RestartSeen(started, first, steps[0].t_ns if steps else None)


def _silence_after_zero(probe, last: Received, deadline_ns: int) -> bool:
    zeros = [r for r in probe.messages("filtered_twist", last.t_ns) if is_zero_twist(r.msg)]
    return bool(zeros) and time.time_ns() - zeros[-1].stamp_ns >= (SILENCE_S + 0.2) * NS


def _zeros_flowing(probe, last: Received, deadline_ns: int) -> bool:
    after = [r for r in probe.messages("filtered_twist") if r.stamp_ns >= deadline_ns]
    return len(after) >= 10


def _norms(msg: Any) -> tuple[float, float]:
    v = twist_values(msg)
    return math.hypot(*v[:3]), math.hypot(*v[3:])


@pytest.fixture(scope="module")
def tracker_killed(live_pipeline: LivePipeline) -> StopSeen:
    timeout = float(filter_parameters(live_pipeline.group)["human_timeout_s"])
    return _kill_and_watch(
        live_pipeline, "hand_tracker", "human_twist", timeout, _silence_after_zero
    )


@pytest.fixture(scope="module")
def tracker_restarted(live_pipeline: LivePipeline, tracker_killed: StopSeen) -> RestartSeen:
    return _restart_and_watch(live_pipeline, "hand_tracker", "human_twist")


@pytest.fixture(scope="module")
def planner_killed(live_pipeline: LivePipeline, tracker_restarted: RestartSeen) -> StopSeen:
    timeout = float(filter_parameters(live_pipeline.group)["robot_timeout_s"])
    return _kill_and_watch(live_pipeline, "robot_policy", "robot_twist", timeout, _zeros_flowing)


@pytest.fixture(scope="module")
def planner_restarted(live_pipeline: LivePipeline, planner_killed: StopSeen) -> RestartSeen:
    return _restart_and_watch(live_pipeline, "robot_policy", "robot_twist")


@pytest.fixture(scope="module")
def stopped_after_restarts(live_pipeline: LivePipeline, planner_restarted: RestartSeen):
    return live_pipeline.group.stop()


def _human_period_s(pipeline: LivePipeline) -> float:
    tracker = parameters_of(pipeline.group.commands["hand_tracker"], {"source_rate_hz": 30.0})
    return 1.0 / float(tracker["source_rate_hz"])


def test_killing_the_hand_tracker_ramps_to_final_zeros_within_the_deadman_bound_then_silence(
    live_pipeline, tracker_killed, record_property
):
    # After the last human input: its answer, the last command repeated every max_output_gap_s
    # (continuous output), the stop ramp, and the stop's zero sent on FINAL_ZEROS (3)
    # consecutive watchdog ticks, then nothing (docs/we_filter_states.md).
    seen = tracker_killed
    assert seen.killed_status == -9
    bound_s = deadman_stop_bound_s(filter_parameters(live_pipeline.group))
    after = seen.outputs_after
    assert after, "no filtered twist after the last human input"
    norms = [_norms(r.msg) for r in after]
    for (lin0, ang0), (lin1, ang1) in itertools.pairwise(norms):
        assert lin1 <= lin0, f"the stop does not ramp down (linear): {norms}"
        assert ang1 <= ang0, f"the stop does not ramp down (angular): {norms}"
    # The first output answers the last human input; if the operator's command had already
    # ramped to exactly zero, it is a zero of its own, repeated until the dead-man's zeros.
    stop = after[1:] if is_zero_twist(after[0].msg) else after
    values = [twist_values(r.msg) for r in stop]
    first_zero = next((k for k, r in enumerate(stop) if is_zero_twist(r.msg)), None)
    assert first_zero is not None, f"no zero twist in the stop: {values}"
    zeros = stop[first_zero:]
    assert all(is_zero_twist(r.msg) for r in zeros), f"outputs after the stop's zero: {values}"
    if is_zero_twist(after[0].msg):
        assert len(zeros) >= FINAL_ZEROS, f"{len(zeros)} zero twists in the stop: {values}"
        zeros = zeros[-FINAL_ZEROS:]  # the dead-man's; the zero repeats came before them
    assert len(zeros) == FINAL_ZEROS, f"{len(zeros)} zero twists in the stop: {values}"
    zero = zeros[0]
    spread_s = (zeros[-1].stamp_ns - zero.stamp_ns) / NS
    spread_bound_s = (FINAL_ZEROS - 1) * WATCHDOG_PERIOD_S + STOP_MARGIN_S
    assert spread_s <= spread_bound_s, (
        f"the {FINAL_ZEROS} final zeros span {spread_s * 1000:.1f} ms, not consecutive ticks "
        f"(bound {spread_bound_s * 1000:.0f} ms)"
    )
    delay_s = (zero.stamp_ns - seen.last_input.stamp_ns) / NS
    record_property("deadman_delay_s", delay_s)
    record_property("deadman_ramp_outputs", len(stop))
    print(
        f"dead-man zero {delay_s * 1000:.1f} ms after the last human stamp (bound {bound_s} s), "
        f"{len(stop)} output(s) in the stop"
    )
    assert delay_s <= bound_s, f"zero {delay_s:.4f} s after the last human stamp > {bound_s} s"
    silence_s = (seen.watched_until_ns - zeros[-1].stamp_ns) / NS
    assert silence_s >= SILENCE_S, f"watched only {silence_s:.2f} s of silence"


def test_killing_the_planner_gives_zero_twists_within_the_stale_robot_bound(
    live_pipeline, planner_killed, record_property
):
    seen = planner_killed
    assert seen.killed_status == -9
    bound_s = stale_planner_bound_s(
        filter_parameters(live_pipeline.group), _human_period_s(live_pipeline)
    )
    late = [r for r in seen.outputs_after if r.stamp_ns >= seen.deadline_ns]
    assert len(late) >= 10, "the filter stopped publishing at the human steps"
    first = next(r for r in seen.outputs_after if is_zero_twist(r.msg))
    delay_s = (first.stamp_ns - seen.last_input.stamp_ns) / NS
    record_property("stale_robot_delay_s", delay_s)
    print(f"first zero {delay_s * 1000:.1f} ms after the last robot stamp (bound {bound_s:.4f} s)")
    assert delay_s <= bound_s, f"zero {delay_s:.4f} s after the last robot stamp > {bound_s:.4f} s"
    nonzero = [r.msg.twist for r in late if not is_zero_twist(r.msg)]
    assert not nonzero, f"{len(nonzero)} non-zero outputs with the planner dead: {nonzero[:2]}"
    assert seen.real_steps_after == 0, f"{seen.real_steps_after} filter steps without a planner"


@pytest.mark.parametrize("which", ["hand_tracker", "robot_policy"])
def test_restarting_a_killed_node_resumes_filtering(which, request, record_property):
    fixture = {"hand_tracker": "tracker_restarted", "robot_policy": "planner_restarted"}[which]
    seen: RestartSeen = request.getfixturevalue(fixture)
    assert seen.first_input is not None, f"the restarted {which} published nothing"
    assert seen.first_step_ns is not None, f"no filter step after {which} came back"
    startup_s = (seen.first_input.t_ns - seen.started_ns) / NS
    resume_s = (seen.first_step_ns - seen.first_input.t_ns) / NS
    record_property(f"{which}_startup_s", startup_s)
    record_property(f"{which}_resume_s", resume_s)
    print(
        f"{which}: first message {startup_s:.2f} s after the restart, steps {resume_s:.2f} s later"
    )
    assert resume_s <= RESUME_BOUND_S, f"filtering resumed {resume_s:.2f} s after {which} came back"
    total_s = startup_s + resume_s
    assert total_s <= RESTART_BOUND_S, f"filtering resumed {total_s:.2f} s after the restart"


def test_sigint_after_the_restarts_ends_every_node_with_exit_status_0(stopped_after_restarts):
    assert len(stopped_after_restarts) == 4
    wrong = [
        r.describe()
        for r in stopped_after_restarts
        if (r.returncode, r.signal_sent) != (0, "SIGINT")
    ]
    assert not wrong, wrong
