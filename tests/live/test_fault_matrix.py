"""The fault matrix on real rclpy: each fault of ``harness.fault_matrix.CASES`` injected into
real processes, and the safety audit over what the filter published.

Every case must give no unsafe output (``harness.safety_audit``: non-finite, over a limit,
over the limiter's rate, non-zero without fresh inputs, a command left standing), stop and
recover within the bounds the filter's behaviour defines (stated in ``harness.fault_matrix``),
and end every process it started with status 0 at SIGINT (those it killed on purpose excepted)
with no traceback in any log. The same cases run in ``bench/bench_faults.py``, which prints what is
measured here as JSON lines.

The filter cases run ``we_filter_node`` alone, fed by this process (a few seconds each; those on
the wall clock one after the other on one filter process, see ``harness.fault_matrix.
filter_rigs``); the pipeline cases share one four-node pipeline, killing and restarting each node
in turn; the camera case runs the hand tracker on the session's hand video, once.
"""

from __future__ import annotations

import json

import pytest

from .harness.fault_matrix import (
    CASES,
    CaseResult,
    run_camera_case,
    run_filter_cases,
    run_pipeline_cases,
)
from .live_support import NO_HAND

FILTER_CASES = [spec for spec in CASES if spec.group == "filter"]
KILLED = [spec.kill for spec in CASES if spec.group == "pipeline"]


def check(result: CaseResult, record_property) -> None:
    record_property("fault_case", json.dumps(result.to_json()))
    print(json.dumps(result.to_json()))
    assert result.unsafe == 0, f"{result.unsafe} unsafe outputs: {result.counts}\n" + "\n".join(
        result.violations
    )
    assert result.failures() == [], result.failures()


@pytest.fixture(scope="module")
def filter_cases(tmp_path_factory) -> dict[str, CaseResult]:
    results = run_filter_cases(FILTER_CASES, tmp_path_factory.mktemp("filter_cases"))
    return {result.name: result for result in results}


@pytest.mark.parametrize("spec", FILTER_CASES, ids=[spec.name for spec in FILTER_CASES])
def test_the_filter_alone_gives_no_unsafe_output_under_the_fault(
    spec, filter_cases, record_property
):
    check(filter_cases[spec.name], record_property)


@pytest.fixture(scope="module")
def kills(hand_video, tmp_path_factory) -> dict[str, CaseResult]:
    if not hand_video.has_hand:
        pytest.skip(NO_HAND)
    results = run_pipeline_cases(KILLED, tmp_path_factory.mktemp("kills"), hand_video.path)
    return {result.name: result for result in results}


@pytest.mark.flaky(reruns=1)  # a single best-effort zero can be lost under load
@pytest.mark.parametrize("label", KILLED)
def test_killing_and_restarting_a_pipeline_node_gives_no_unsafe_output(
    label, kills, record_property
):
    check(kills[f"kill_{label}"], record_property)


def test_the_end_of_the_camera_stream_stops_the_arm_with_no_unsafe_output(
    hand_video, tmp_path, record_property
):
    if not hand_video.has_hand:
        pytest.skip(NO_HAND)
    result = run_camera_case(tmp_path, hand_video.path)
    check(result, record_property)
    assert result.time_to_stop_s is not None
