"""The running pipeline (four processes, nothing killed): one filtered twist per human twist, the
arm moves, the tracker follows the hand, and SIGINT ends every node with status 0.

One pipeline serves the whole module. ``flow_window`` watches it for :data:`WINDOW_S` seconds
once it flows; the tests assert on what was seen then, so the stop (``flow_stopped``) may come
before or after them.
"""

from __future__ import annotations

import bisect
import math
import time
from dataclasses import dataclass

import pytest
from we_bringup.summary import pair_outputs_with_inputs
from we_filter.output_state import FINAL_ZEROS

from .live_support import (
    NEEDS_HANDS,
    LivePipeline,
    Received,
    filter_parameters,
    is_zero_twist,
    twist_values,
)

WINDOW_S = 5.0
SETTLE_S = 1.0  # after the flow starts: the clutch engages and the filter has robot input
# A liveness floor, not a speed target (those live in bench/bench_pipeline.py): the tracker reads
# the video at 30 Hz, but on 2 cores shared by five processes it has been measured at 13-25 Hz.
MIN_HUMAN_RATE_HZ = 10.0
MIN_ARM_TRAVEL_M = 0.02
STALE_MARGIN_S = 0.02


@dataclass(frozen=True)
class FlowWindow:
    start_ns: int
    end_ns: int
    human: list[Received]  # every human twist seen, the window's and the others
    filtered: list[Received]  # every filtered twist seen
    ee_pose: list[Received]
    tracked: list[Received]
    human_timeout_s: float
    max_output_gap_s: float


# The output limiter off here: with it on, the filter's watchdog also publishes stop-ramp and
# catch-up commands between human steps (checked by test_pipeline_safety.py and the fault
# matrix). With it off, the watchdog's outputs between human steps are exact copies: the last
# command repeated after max_output_gap_s without an output (continuous output), and the final
# zeros of a stop (docs/we_filter_states.md).
PIPELINE_PARAMETERS = {"we_filter": {"max_linear_accel": 0.0, "max_angular_accel": 0.0}}


@pytest.fixture(scope="module")
def flow_window(live_pipeline: LivePipeline) -> FlowWindow:
    time.sleep(SETTLE_S)
    start = time.time_ns()
    time.sleep(WINDOW_S)
    end = time.time_ns()
    probe = live_pipeline.probe
    parameters = filter_parameters(live_pipeline.group)
    timeout_s = float(parameters["human_timeout_s"])
    time.sleep(timeout_s + 0.3)  # the answers to the window's last human twists arrive
    exited = live_pipeline.group.exited()
    assert not exited, f"processes exited during the window: {exited}"
    return FlowWindow(
        start,
        end,
        sorted(probe.messages("human_twist"), key=lambda r: r.stamp_ns),
        sorted(probe.messages("filtered_twist"), key=lambda r: r.stamp_ns),
        probe.messages("ee_pose", start, end),
        probe.messages("hand_tracked", start, end),
        timeout_s,
        float(parameters["max_output_gap_s"]),
    )


@pytest.fixture(scope="module")
def flow_stopped(live_pipeline: LivePipeline, flow_window: FlowWindow):
    return live_pipeline.group.stop()


@pytest.mark.flaky(reruns=1)  # timing on 2 shared cores; a real fault fails twice
def test_filtered_twists_arrive_one_to_one_with_human_twists(flow_window):
    # Paired as in the bag summary (we_bringup.summary.pair_outputs_with_inputs): in order, each
    # filtered twist stamped within human_timeout_s T of its human twist's frame and close to
    # when the probe received that twist. The watchdog's repeats (the previous command again,
    # max_output_gap_s or more after it: continuous output) answer no input and are left out
    # of the pairing: a repeat due when a human twist arrives goes out just before its answer.
    # The edges, by stamp: a human twist of the window (frame in [start, end]) is answered by a
    # filtered twist stamped before end + T, and the probe kept watching T + 0.3 s past the end,
    # so every one of them must be paired; a filtered twist stamped in [start + T, end] answers
    # a frame of the window, so each of them must be paired too (those of [start, start + T)
    # may answer frames before the start), or be a repeat, a stop's final zero or the
    # dead-man's zero (_watchdog_outputs). A human twist the probe received within
    # STALE_MARGIN_S of T after its frame (MediaPipe on an overloaded machine) may be one the
    # filter dropped as stale: left out, and counted.
    window = flow_window
    timeout = int(window.human_timeout_s * 1e9)
    human, filtered = window.human, window.filtered
    repeats = _repeats(window)
    candidates = [j for j in range(len(filtered)) if j not in repeats]
    pairs, _, _ = pair_outputs_with_inputs(
        [h.stamp_ns for h in human],
        [h.t_ns for h in human],
        [filtered[j].stamp_ns for j in candidates],
        timeout,
    )
    pairs = [(i, candidates[k]) for i, k in pairs]
    paired_inputs = {i for i, _ in pairs}
    paired_outputs = {j for _, j in pairs}
    stale = timeout - int(STALE_MARGIN_S * 1e9)
    ours = [i for i, h in enumerate(human) if window.start_ns <= h.stamp_ns <= window.end_ns]
    late = [i for i in ours if human[i].t_ns - human[i].stamp_ns >= stale]
    unanswered = [i for i in ours if i not in paired_inputs and i not in late]
    answers = [
        j
        for j, f in enumerate(filtered)
        if window.start_ns + timeout <= f.stamp_ns <= window.end_ns
    ]
    kinds = _watchdog_outputs(window, paired_outputs, repeats)
    watchdog = [j for j in answers if j not in paired_outputs]
    extra = [j for j in watchdog if kinds[j] is None]
    by_kind = {kind: sum(kinds[j] == kind for j in watchdog) for kind in _WATCHDOG_KINDS}
    duration_s = (window.end_ns - window.start_ns) / 1e9
    print(
        f"{len(ours)} human twists in {duration_s:.1f} s ({len(late)} late), "
        f"{len(answers)} filtered twists stamped in [start + T, end]: "
        f"{len(answers) - len(watchdog)} answers, the watchdog's {by_kind}; "
        f"{len(pairs)} pairs overall"
    )
    assert len(ours) >= MIN_HUMAN_RATE_HZ * duration_s, f"{len(ours)} human twists"
    details = [
        f"received {(human[i].t_ns - human[i].stamp_ns) / 1e6:.1f} ms after its frame"
        for i in unanswered
    ]
    assert not unanswered, f"{len(unanswered)} of {len(ours)} got no filtered twist: {details}"
    details = [_describe(window, j) for j in extra[:5]]
    assert not extra, (
        f"{len(extra)} filtered twists answer no human twist of the window and are neither a "
        f"repeat, a final zero nor the dead-man's zero: {details}"
    )


_WATCHDOG_KINDS = ("repeat", "final_zero", "deadman_zero")


def _repeats(window: FlowWindow) -> set[int]:
    """The filtered twists that repeat the previous one exactly, ``max_output_gap_s`` or more
    after it by the stamps (the filter's clock): continuous output (docs/we_filter_states.md;
    the limiter off, so a repeat is an exact copy)."""
    gap = round(window.max_output_gap_s * 1e9)
    out = window.filtered
    return {
        j
        for j in range(1, len(out))
        if twist_values(out[j].msg) == twist_values(out[j - 1].msg)
        and out[j].stamp_ns - out[j - 1].stamp_ns >= gap
    }


def _watchdog_outputs(window: FlowWindow, paired: set[int], repeats: set[int]) -> list[str | None]:
    """What each filtered twist that answers no human twist is, by the filter's documented
    output (docs/we_filter_states.md; the limiter off, so no ramp or catch-up): ``repeat`` (see
    :func:`_repeats`); ``final_zero``, a zero after a zero, at most FINAL_ZEROS - 1 of them in
    a row (a stop's zero goes out on FINAL_ZEROS ticks); ``deadman_zero``, a zero stamped
    ``human_timeout_s`` or more after the latest human twist stamped before it; None for
    anything else, and for the answers (``paired``)."""
    timeout = round(window.human_timeout_s * 1e9)
    human_stamps = [h.stamp_ns for h in window.human]
    kinds: list[str | None] = []
    run = 0  # final zeros in a row before this output
    for j, out in enumerate(window.filtered):
        kind = None
        zero = is_zero_twist(out.msg)
        if j in repeats:
            kind = "repeat"
        elif j not in paired and zero:
            if j > 0 and is_zero_twist(window.filtered[j - 1].msg) and run < FINAL_ZEROS - 1:
                kind = "final_zero"
            else:
                latest = bisect.bisect_right(human_stamps, out.stamp_ns) - 1
                if latest < 0 or out.stamp_ns - human_stamps[latest] >= timeout:
                    kind = "deadman_zero"
        run = run + 1 if kind == "final_zero" else 0
        kinds.append(kind)
    return kinds


def _describe(window: FlowWindow, j: int) -> str:
    out = window.filtered[j]
    before = window.filtered[j - 1] if j > 0 else None
    gap = "" if before is None else f", {(out.stamp_ns - before.stamp_ns) / 1e6:.1f} ms after "
    previous = "" if before is None else f"{twist_values(before.msg)}"
    return f"#{j} {twist_values(out.msg)}{gap}{previous}"


def test_the_arm_moves(flow_window):
    poses = [r.msg.pose.position for r in flow_window.ee_pose]
    assert len(poses) > 10, f"{len(poses)} ee_pose messages in {WINDOW_S} s"
    first = poses[0]
    travel = max(math.dist((p.x, p.y, p.z), (first.x, first.y, first.z)) for p in poses)
    print(f"the end effector moved up to {travel * 100:.1f} cm from its first pose")
    assert travel >= MIN_ARM_TRAVEL_M, f"the end effector moved only {travel * 100:.2f} cm"


@NEEDS_HANDS
def test_the_tracker_tracks_the_hand_and_commands_motion(flow_window):
    tracked = [r.msg.data for r in flow_window.tracked]
    assert tracked, "no hand_tracked message in the window"
    assert sum(tracked) / len(tracked) >= 0.9, f"tracked in {sum(tracked)} of {len(tracked)}"
    fastest = max(math.hypot(*twist_values(h.msg)[:3]) for h in flow_window.human)
    assert fastest >= 0.02, f"the fastest human twist is only {fastest:.4f} m/s"


def test_sigint_ends_every_node_with_exit_status_0(flow_stopped):
    assert {r.label for r in flow_stopped} == {
        "hand_tracker",
        "robot_policy",
        "we_filter",
        "sim_robot",
    }
    wrong = [
        r.describe() for r in flow_stopped if not (r.returncode == 0 and r.signal_sent == "SIGINT")
    ]
    assert not wrong, wrong
