"""Every benchmark runs: ``bench/bench_*.py --quick`` (tiny sizes) as a process of its own, from
the repository root, as ``make bench`` runs them, exits 0 and prints only JSON objects, one a
line. New scripts are covered by the glob. Speed is not judged here (the benchmarks report it);
each run is bounded, and on overrun its whole process group (the script and what it started) is
stopped.

The scripts run :data:`AT_ONCE` at a time, the longest first (:data:`EXPECTED_S`), each in a ROS
domain of its own (the test's isolation is not passed on, so each script takes a fresh one): most
of a quick run waits on a real-time rate, a discovery or a child process, which left a core idle
when they ran one after the other. Measured on the loaded 2-core machine, the whole file: 157 s
one at a time, 73 s two at a time, 51 s three at a time.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import pytest
from we_common.dds import MARKER

REPO = Path(__file__).resolve().parents[1]
SCRIPTS = sorted((REPO / "bench").glob("bench_*.py"))
# A quick run takes seconds to a minute; a loaded 2-core machine (MediaPipe, PyBullet, node
# processes starting) several times that.
QUICK_TIMEOUT_S = 300.0
STOP_TIMEOUT_S = 10.0
AT_ONCE = min(3, (os.cpu_count() or 1) + 1)  # one more than the cores: each run mostly waits
# Quick-run wall times (s) measured on the loaded 2-core machine, for the order only (longest
# first); a script not listed goes first.
EXPECTED_S = {
    "bench_filter_node": 35,
    "bench_pipeline": 27,
    "bench_live_offline": 18,
    "bench_sim": 13,
    "bench_eval": 12,
    "bench_faults": 10,
    "bench_output_gap": 8,
    "bench_hand_tracker": 3,
    "bench_filter_step": 1,
}


@dataclass(frozen=True)
class QuickRun:
    status: int | None  # None: it ran over QUICK_TIMEOUT_S and was stopped
    out: str
    err: str


def own_domain_env() -> dict[str, str]:
    """This environment without the test run's DDS isolation marker: the script isolates itself
    in a domain of its own (we_common.dds), so scripts running at once never see each other."""
    return {k: v for k, v in os.environ.items() if k not in (MARKER, "ROS_DOMAIN_ID")}


def run_quick(script: Path, env: dict[str, str] | None = None) -> QuickRun:
    """``python script --quick`` in its own process group: status, stdout, stderr."""
    process = subprocess.Popen(
        [sys.executable, str(script), "--quick"],
        cwd=REPO,
        env=env if env is not None else own_domain_env(),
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
        return QuickRun(None, out, err)
    return QuickRun(process.returncode, out, err)


def checked(script: Path, run: QuickRun) -> QuickRun:
    if run.status is None:
        pytest.fail(
            f"{script.name} --quick ran over {QUICK_TIMEOUT_S:g} s; stdout:\n{run.out}\n"
            f"stderr (end):\n{run.err[-3000:]}"
        )
    return run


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


def test_the_expected_times_name_only_scripts_that_exist():
    assert set(EXPECTED_S) <= {s.stem for s in SCRIPTS}, sorted(EXPECTED_S)


@pytest.fixture(scope="module")
def quick_runs(request) -> dict[Path, QuickRun]:
    """The quick runs of the scripts the session's tests ask for, :data:`AT_ONCE` at a time."""
    wanted = {
        item.callspec.params["script"]
        for item in request.session.items
        if getattr(item, "originalname", None) == QUICK_TEST and hasattr(item, "callspec")
    }
    scripts = sorted(wanted, key=lambda s: -EXPECTED_S.get(s.stem, 1e9))
    with ThreadPoolExecutor(max_workers=AT_ONCE) as pool:
        return dict(zip(scripts, pool.map(run_quick, scripts), strict=True))


QUICK_TEST = "test_a_benchmark_runs_quick_and_prints_json_objects"


@pytest.mark.slow
@pytest.mark.parametrize("script", SCRIPTS, ids=[s.stem for s in SCRIPTS])
def test_a_benchmark_runs_quick_and_prints_json_objects(script, quick_runs):
    run = checked(script, quick_runs[script])
    assert (
        run.status == 0
    ), f"{script.name} --quick exited {run.status}; stderr (end):\n{run.err[-3000:]}"
    objects = json_objects(script, run.out)
    assert all("name" in o for o in objects), objects


@pytest.mark.slow
def test_the_hand_tracker_benchmark_without_the_photographs_says_it_skipped(tmp_path):
    script = REPO / "bench" / "bench_hand_tracker.py"
    run = checked(script, run_quick(script, {**own_domain_env(), "WE_SHARED_DIR": str(tmp_path)}))
    status, out, err = run.status, run.out, run.err
    assert status == 0, err[-3000:]
    [line] = json_objects(REPO / "bench" / "bench_hand_tracker.py", out)
    assert line["name"] == "hand_tracker"
    assert "absent" in line["skipped"]
