"""Every benchmark runs: ``bench/bench_*.py --quick`` (tiny sizes) as a process of its own, from
the repository root, as ``make bench`` runs them, exits 0 and prints only JSON objects, one a
line. New scripts are covered by the glob. Speed is not judged here (the benchmarks report it);
each run is bounded, and on overrun its whole process group (the script and what it started) is
stopped.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SCRIPTS = sorted((REPO / "bench").glob("bench_*.py"))
# A quick run takes seconds to a minute; a loaded 2-core machine (MediaPipe, PyBullet, node
# processes starting) several times that.
QUICK_TIMEOUT_S = 300.0
STOP_TIMEOUT_S = 10.0


def run_quick(script: Path, env: dict[str, str] | None = None) -> tuple[int, str, str]:
    """``python script --quick`` in its own process group: status, stdout, stderr."""
    process = subprocess.Popen(
        [sys.executable, str(script), "--quick"],
        cwd=REPO,
        env=env if env is not None else dict(os.environ),
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        out, err = process.communicate(timeout=QUICK_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGINT)
        try:
            out, err = process.communicate(timeout=STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            out, err = process.communicate()
        pytest.fail(
            f"{script.name} --quick ran over {QUICK_TIMEOUT_S:g} s; stdout:\n{out}\n"
            f"stderr (end):\n{err[-3000:]}"
        )
    return process.returncode, out, err


def json_objects(script: Path, out: str) -> list[dict]:
    lines = out.splitlines()
    assert lines, f"{script.name} --quick printed nothing"
    objects = []
    for number, line in enumerate(lines, 1):
        try:
            value = json.loads(line)
        except json.JSONDecodeError as err:
            pytest.fail(f"{script.name} stdout line {number} is not JSON ({err}): {line!r}")
        assert isinstance(value, dict), f"{script.name} line {number} is no object: {line!r}"
        objects.append(value)
    return objects


def test_there_are_benchmarks_to_run():
    assert len(SCRIPTS) >= 4, SCRIPTS


@pytest.mark.slow
@pytest.mark.parametrize("script", SCRIPTS, ids=[s.stem for s in SCRIPTS])
def test_a_benchmark_runs_quick_and_prints_json_objects(script):
    status, out, err = run_quick(script)
    assert status == 0, f"{script.name} --quick exited {status}; stderr (end):\n{err[-3000:]}"
    objects = json_objects(script, out)
    assert all("name" in o for o in objects), objects


@pytest.mark.slow
def test_the_hand_tracker_benchmark_without_the_photographs_says_it_skipped(tmp_path):
    status, out, err = run_quick(
        REPO / "bench" / "bench_hand_tracker.py", {**os.environ, "WE_SHARED_DIR": str(tmp_path)}
    )
    assert status == 0, err[-3000:]
    [line] = json_objects(REPO / "bench" / "bench_hand_tracker.py", out)
    assert line["name"] == "hand_tracker"
    assert "absent" in line["skipped"]
