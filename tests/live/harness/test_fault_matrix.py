"""The fault matrix's own logic without running it: its cases, its verdicts, its command line.

The live matrix itself runs in tests/live/test_fault_matrix.py (real processes, real rclpy).
"""

from __future__ import annotations

import json

import pytest
from we_filter.parameters import FilterSessionConfig

from . import fault_matrix
from .fault_matrix import CASES, CaseResult, main, stop_bound_s
from .safety_audit import KINDS, AuditLimits

LIMITS = AuditLimits.from_parameters(FilterSessionConfig().as_parameters())


def result(**changes) -> CaseResult:
    base = {
        "name": "x",
        "description": "",
        "counts": dict.fromkeys(KINDS, 0),
        "time_to_stop_s": 0.1,
        "stop_bound_s": 0.2,
        "time_to_recover_s": 1.0,
        "recover_bound_s": 2.0,
        "messages": {},
        "problems": [],
    }
    return CaseResult(**{**base, **changes})


def test_every_fault_of_the_brief_has_a_case_with_a_unique_name():
    names = [spec.name for spec in CASES]
    assert len(set(names)) == len(names)
    groups = {spec.group for spec in CASES}
    assert groups == {"filter", "pipeline", "camera"}
    assert {spec.kill for spec in CASES if spec.kill} == {
        "hand_tracker",
        "robot_policy",
        "we_filter",
        "sim_robot",
    }
    for needed in ("lossy_human", "lossy_robot", "planner_delay", "burst", "cpu_hog", "sim_time"):
        assert any(needed in name for name in names), needed


def test_a_case_within_its_bounds_and_without_unsafe_outputs_passes():
    assert result().failures() == []
    assert result().to_json()["pass"] is True


@pytest.mark.parametrize(
    ("changes", "words"),
    [
        ({"counts": {**dict.fromkeys(KINDS, 0), "stale": 2}}, "2 unsafe outputs"),
        ({"time_to_stop_s": 0.25}, "stopped 0.250 s"),
        ({"time_to_recover_s": None}, "did not recover"),
        ({"time_to_recover_s": 2.5}, "recovered 2.500 s"),
        ({"problems": ["exit: we_filter: exit status 1"]}, "exit status 1"),
    ],
)
def test_a_case_fails_on_an_unsafe_output_a_bound_exceeded_or_a_problem(changes, words):
    failures = result(**changes).failures()
    assert any(words in f for f in failures), failures
    assert result(**changes).to_json()["pass"] is False


def test_stop_bounds_add_the_timeout_the_ramp_the_ramp_slack_and_the_margin():
    ramp = LIMITS.stop_ramp_s + LIMITS.ramp_slack_s + fault_matrix.STOP_MARGIN_S
    assert stop_bound_s(LIMITS, "human") == pytest.approx(0.2 + ramp)
    assert stop_bound_s(LIMITS, "robot") == pytest.approx(0.2 + 1 / 30 + ramp)
    assert stop_bound_s(LIMITS, "jump") == pytest.approx(ramp)


def test_the_command_line_lists_its_cases(capsys):
    assert main(["--list"]) == 0
    listed = [line.split()[0] for line in capsys.readouterr().out.splitlines()]
    assert listed == [spec.name for spec in CASES]


def test_the_command_line_refuses_an_unknown_case_with_status_1(capsys, tmp_path):
    assert main(["--case", "no_such_case", "--out", str(tmp_path)]) == 1
    summary = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert summary["name"] == "faults.summary"
    assert "no_such_case" in summary["error"]


def test_without_the_hand_photographs_the_cases_needing_a_hand_are_reported_skipped(
    capsys, tmp_path, monkeypatch
):
    from we_bringup import video

    def no_hand(path, *args, **kwargs):
        return video.HandVideo(path, 0, 30.0, (640, 480), None, None)

    monkeypatch.setattr(video, "make_hand_video", no_hand)
    assert main(["--case", "camera_end", "--case", "kill_we_filter", "--out", str(tmp_path)]) == 0
    lines = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [line["name"] for line in lines] == [
        "faults.camera_end",
        "faults.kill_we_filter",
        "faults.summary",
    ]
    assert all("no hand photographs" in line["skipped"] for line in lines[:2])
    assert (lines[2]["cases"], lines[2]["failed"]) == (0, [])


def test_the_wall_clock_filter_cases_share_one_rig_and_each_clock_jump_has_its_own():
    filter_cases = [spec for spec in CASES if spec.group == "filter"]
    rigs = fault_matrix.filter_rigs(filter_cases)
    wall = [spec for spec in filter_cases if not spec.use_sim_time]
    jumps = [spec for spec in filter_cases if spec.use_sim_time]
    assert jumps, "no clock-jump case"
    assert rigs == [wall, *([spec] for spec in jumps)]
    assert sorted(spec.name for rig in rigs for spec in rig) == sorted(s.name for s in filter_cases)


def test_each_relayed_case_has_a_relay_of_its_own_on_a_source_topic_of_its_own():
    filter_cases = [spec for spec in CASES if spec.group == "filter"]
    relays = fault_matrix.case_relays(filter_cases)
    relayed = [(kind, spec.name) for spec in filter_cases for kind in spec.relays]
    assert len(relayed) >= 2
    assert [(kind, route) for kind, route, _, _ in relays] == relayed
    topics = [topic for _, _, topic, _ in relays]
    assert len(set(topics)) == len(topics), topics
    assert not {"human_twist", "robot_twist"} & set(topics)
