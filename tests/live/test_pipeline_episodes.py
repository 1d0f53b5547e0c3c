"""``we_pipeline`` episodes over DDS, as a new user runs it: the model operator completes a WE
episode; a node that dies ends the run naming it, the bag kept; bad input is refused up front.

Each test starts the runner as its console script (in this test run's isolated domain: the runner
keeps the inherited one) and waits, bounded, for it to end; the runner's children live in their
own session and die with it (PR_SET_PDEATHSIG), and only processes this test started (the runner,
and one node it reports by its process id) are ever signalled.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import threading
import time
from pathlib import Path

import pytest
from we_bringup.episode_video import MIN_SIZE, read_video
from we_bringup.runner import find_executable
from we_bringup.summary import summarize_bag

# One WE episode of the model operator: ~13 s simulated (the offline evaluation's median), the
# nodes' start (PyBullet, DDS discovery) and the stop, on a 2-core machine that may be loaded
# several times over by other work (the simulation then runs well below real time).
EPISODE_TIMEOUT_S = 420.0
STARTUP_TIMEOUT_S = 120.0
EXIT_TIMEOUT_S = 90.0


def _we_pipeline() -> str:
    return str(find_executable("we_bringup", "we_pipeline"))


class Runner:
    """The runner as a child process, its output collected by two reader threads."""

    def __init__(self, argv: list[str]) -> None:
        self.process = subprocess.Popen(
            [_we_pipeline(), *argv],
            env=dict(os.environ),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        self.lines: list[str] = []
        self.errors: list[str] = []
        self._readers = [
            threading.Thread(target=self.lines.extend, args=(self.process.stdout,), daemon=True),
            threading.Thread(target=self.errors.extend, args=(self.process.stderr,), daemon=True),
        ]
        for reader in self._readers:
            reader.start()

    def wait_for_line(self, pattern: str, timeout_s: float) -> re.Match | None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            for line in list(self.lines):
                found = re.search(pattern, line)
                if found:
                    return found
            if self.process.poll() is not None:
                return None
            time.sleep(0.1)
        return None

    def finish(self, timeout_s: float) -> int:
        """The exit status; after ``timeout_s`` the runner gets SIGINT (its clean stop), then
        SIGKILL (its children get SIGTERM from the kernel when it dies)."""
        try:
            return self.process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout=EXIT_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=10)
            pytest.fail(f"we_pipeline did not end within {timeout_s:g} s:\n{self.output()}")
        finally:
            for reader in self._readers:
                reader.join(timeout=5)

    def output(self) -> str:
        return "".join(self.lines[-40:]) + "\n--- stderr ---\n" + "".join(self.errors[-40:])


@pytest.fixture(scope="module")
def we_episode(tmp_path_factory):
    out = tmp_path_factory.mktemp("we_episode")
    runner = Runner(["--episodes", "1", "--mode", "we", "--seed", "0", "--out", str(out)])
    status = runner.finish(EPISODE_TIMEOUT_S)
    return status, runner, out


def test_one_we_episode_of_the_model_operator_over_dds_ends_in_success(we_episode):
    status, runner, out = we_episode
    assert status == 0, runner.output()
    progress = [line for line in runner.lines if "episode 1/1 (we, seed 0)" in line]
    assert len(progress) == 1, runner.output()
    assert ": success in " in progress[0]
    summary = json.loads((out / "summary.json").read_text())
    first = summary["episodes"][0]
    assert first["outcome"] == "success"
    # a success ends with the object released in the bin: held during the episode, not at its end
    assert first["task_status"]["grasped"] is True
    assert first["task_status"]["lifted"] is True
    assert 0.0 < first["duration_s"] < 60.0
    assert 0.0 <= first["cosine_distance_eq7"] <= 2.0
    assert 0.0 < first["action_acceptance_eq8"] <= 1.0


def test_the_episode_video_decodes_at_the_size_and_rate_asked(we_episode):
    status, runner, out = we_episode
    info = read_video(out / "episodes.mp4")
    assert info.size[0] >= MIN_SIZE[0]
    assert info.size[1] >= MIN_SIZE[1]
    assert info.fps >= 10.0
    assert info.frames >= 10


def test_the_episode_plot_is_written_from_the_bag(we_episode):
    status, runner, out = we_episode
    plot = out / "plots" / "episode_0.png"
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_node_that_dies_ends_the_run_naming_it_and_the_bag_stays_readable(tmp_path):
    runner = Runner(["--duration", "600", "--out", str(tmp_path)])
    found = runner.wait_for_line(r"process ids: .*we_filter (\d+)", STARTUP_TIMEOUT_S)
    if found is None:
        runner.finish(EXIT_TIMEOUT_S)
        pytest.fail(f"no process ids line:\n{runner.output()}")
    sim_log = tmp_path / "logs" / "sim_robot.log"
    deadline = time.monotonic() + STARTUP_TIMEOUT_S
    while time.monotonic() < deadline and "Panda in PyBullet" not in _text(sim_log):
        time.sleep(0.2)
    time.sleep(5.0)  # the recorder subscribes once it sees the topics
    os.kill(int(found.group(1)), signal.SIGKILL)  # the runner's child, named by the runner
    status = runner.finish(EXIT_TIMEOUT_S + 60.0)
    assert status == 1, runner.output()
    died = [e for e in runner.errors if "we_filter died during the run" in e]
    assert died, runner.output()
    assert "killed by SIGKILL" in died[0]
    summary = summarize_bag(tmp_path / "bag")
    assert summary.messages > 0
    assert summary.topic("task_status").count > 0


def _text(path: Path) -> str:
    try:
        return path.read_text(errors="replace")
    except OSError:
        return ""


def _processes_naming(text: str) -> list[int]:
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        if text in cmdline:
            pids.append(int(entry.name))
    return pids


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--episodes", "0"], "--episodes 0: the run needs at least 1 episode"),
        (["--operator", "hand", "--video", "{tmp}/missing.mp4"], "no such file or folder"),
        (["--operator", "hand", "--video", "{tmp}/broken.mp4"], "cannot decode a frame"),
    ],
)
def test_bad_input_is_one_error_line_and_status_2_with_no_process_left(
    tmp_path, arguments, message
):
    (tmp_path / "broken.mp4").write_bytes(b"\x00 not a video" * 100)
    out = tmp_path / "out"
    argv = [a.format(tmp=tmp_path) for a in arguments] + ["--out", str(out)]
    result = subprocess.run(
        [_we_pipeline(), *argv],
        env=dict(os.environ),
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert result.returncode == 2
    errors = result.stderr.strip().splitlines()
    assert len(errors) == 1, result.stderr
    assert errors[0].startswith("we_pipeline: error: ")
    assert message in errors[0]
    assert not out.exists()
    assert _processes_naming(str(out)) == []
