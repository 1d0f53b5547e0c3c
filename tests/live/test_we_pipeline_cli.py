"""``we_pipeline`` as a user runs it: Ctrl-C (SIGINT) ends it cleanly, with a bag and a summary.

The runner is started as its console script with the generated hand video, left running until
the pipeline has flowed for a few seconds (its own log lines and the bag summary say so), then
sent SIGINT as a terminal's Ctrl-C would (to the runner only: its children are in their own
session). Bounded: every wait has a timeout, and the test kills the runner if it outlives them.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import threading
import time

import pytest
from we_bringup.runner import find_executable

from .live_support import NO_HAND

RUN_S = 8.0  # after the runner says it runs: start-up (~5 s) plus a few seconds of flow
STARTUP_TIMEOUT_S = 60.0
EXIT_TIMEOUT_S = 60.0  # the stop (SIGINT, at most 15 s + 5 s of escalation) and the summary


@pytest.fixture(scope="module")
def interrupted_run(hand_video, tmp_path_factory):
    out = tmp_path_factory.mktemp("we_pipeline")
    argv = [str(find_executable("we_bringup", "we_pipeline")), "--out", str(out)]
    argv += ["--operator", "hand", "--video", str(hand_video.path)]
    runner = subprocess.Popen(
        argv,
        env=dict(os.environ),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    lines: list[str] = []
    errors: list[str] = []
    readers = [
        threading.Thread(target=lambda: lines.extend(runner.stdout), daemon=True),
        threading.Thread(target=lambda: errors.extend(runner.stderr), daemon=True),
    ]
    for reader in readers:
        reader.start()
    try:
        deadline = time.monotonic() + STARTUP_TIMEOUT_S
        while time.monotonic() < deadline and not any("running until Ctrl-C" in x for x in lines):
            if runner.poll() is not None:
                break
            time.sleep(0.1)
        time.sleep(RUN_S)
        interrupted_at = time.monotonic()
        runner.send_signal(signal.SIGINT)
        status = runner.wait(timeout=EXIT_TIMEOUT_S)
        exit_s = time.monotonic() - interrupted_at
    finally:
        if runner.poll() is None:
            runner.kill()
            runner.wait(timeout=10)
    for reader in readers:
        reader.join(timeout=5)
    return status, exit_s, "".join(lines), "".join(errors), out


def test_ctrl_c_ends_we_pipeline_with_status_0_and_no_traceback(interrupted_run):
    status, exit_s, stdout, stderr, _ = interrupted_run
    print(f"we_pipeline exited {status} {exit_s:.2f} s after SIGINT")
    assert status == 0, f"exit status {status}\n{stdout}\n{stderr}"
    assert "Traceback" not in stderr + stdout
    for label in ("we_record", "sim_robot", "robot_policy", "we_filter", "hand_tracker"):
        assert re.search(rf"{label}: exit status 0 after SIGINT", stdout), stdout


def test_ctrl_c_leaves_no_child_process_behind(interrupted_run):
    _, _, stdout, _, _ = interrupted_run
    match = re.search(r"process ids: (.*)", stdout)
    assert match, stdout
    pids = [int(word) for word in match.group(1).replace(",", " ").split() if word.isdigit()]
    assert len(pids) == 5, match.group(1)
    alive = []
    for pid in pids:
        try:
            os.kill(pid, 0)
            alive.append(pid)
        except ProcessLookupError:
            pass
    assert not alive, f"processes {alive} still exist after we_pipeline exited"


def test_we_pipeline_records_a_bag_and_summarises_it(interrupted_run, hand_video):
    if not hand_video.has_hand:
        pytest.skip(NO_HAND)
    _, _, stdout, _, out = interrupted_run
    assert (out / "bag").is_dir()
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    counts = {t["topic"]: t["count"] for t in summary["topics"]}
    for topic in ("human_twist", "robot_twist", "filtered_twist", "ee_pose", "task_status"):
        assert counts.get(f"/teleop/{topic}", 0) > 10, counts
    assert summary["receive_latency"]["pairs"] > 10, summary["receive_latency"]
    assert "latency, recorder receive times: p50" in stdout
    assert summary["episodes"], "no task outcome"
