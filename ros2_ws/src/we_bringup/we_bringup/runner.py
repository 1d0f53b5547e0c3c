"""``we_pipeline``: the WE-Filter pipeline as separate processes, without ``ros2 launch``.

Usage::

    we_pipeline [--operator {model,hand}] [--episodes N] [--duration S] [--mode MODE]
                [--seed S] [--out DIR] [--overwrite] [--video PATH | --camera INDEX]
                [--hands DIR] [--no-loop] [--gui] [--clock {sim,wall}]
                [--param NODE:NAME:=VALUE] [--no-record] [--no-scene-video] [--live-camera]
                [--no-isolate]
    we_pipeline --summarize BAG

It starts the nodes of the operator's pipeline (:data:`we_bringup.pipeline.OPERATORS`: ``model``,
the default, runs sim_operator; ``hand`` runs hand_tracker on ``--video``, ``--camera`` or a
video generated from the hand photographs) and the recorder ``we_record`` as child processes
with the arguments ``ros2 run`` would pass (:func:`node_command`). An episode supervisor
(:mod:`we_bringup.supervisor`, an rclpy node in this process) prints one line per ended episode
(outcome, duration, real-time factor, Eq. 7, Eq. 8) and resets the nodes (their ``~/reset``)
for the next one. ``--seed S`` is the base seed of sim_robot, robot_policy and sim_operator:
after k resets each takes episode k's seeds from ``we_common.episode_seeds(S, k)``, the offline
evaluation's (``we_eval --seed S``), so live episode k meets offline episode k's scene, goal noise
and operator stream. The run ends after ``--episodes`` episodes, after
``--duration`` wall-clock seconds, on Ctrl-C / SIGTERM, or when a node dies (named, status 1);
then it stops the processes (:meth:`ProcessGroup.stop`: SIGINT, SIGTERM to what still runs 15 s
later, SIGKILL 5 s after that, each escalation printed), checks every exit status and prints the
summary of the bag (:mod:`we_bringup.summary`). Files, under ``--out`` (default
``out/pipeline``): ``bag/`` (rosbag2, mcap), ``logs/<process>.log`` (each process's stdout and
stderr), ``episodes.mp4`` (the ended episodes rendered from the bag after the run with
sim_robot's scene and camera, :mod:`we_bringup.episode_render`; ``--live-camera``: from
sim_robot's live camera, which costs the simulation real time),
``plots/episode_<n>.png`` (:mod:`we_bringup.episode_plot`), ``hand.avi`` (the generated hand
video) and ``summary.json`` (its ``episodes``: outcome, duration, Eq. 7, Eq. 8 of each).

Clock (``--clock``): with the model operator every node follows sim_robot's ``/clock`` by
default, so a machine too slow for real time slows the whole loop alike (the simulation still
runs paced by the wall clock, its real-time factor in each progress line); with the hand
tracker, whose camera runs in real time, the system clock.

Bad input (a ``--video`` that does not exist or that OpenCV cannot decode, ``--episodes 0``,
``--video`` or ``--camera`` without ``--operator hand``) is one error line and exit status 2,
before anything starts.

Executables come from the ament index (``<prefix>/lib/<package>/<executable>``, a sourced colcon
install), else from the directory of this interpreter (a venv with the packages pip-installed),
else from ``PATH``; the nodes' parameter files (we_bringup's own) from
``<share>/we_bringup/config``, else from its source tree (an editable install:
``ros2_ws/src/we_bringup/config``).

DDS: unless ``--no-isolate``, the run gets a private ROS domain with localhost-only discovery
(:func:`we_common.dds.isolate`), which the children inherit; ``--no-isolate`` keeps the
environment's ``ROS_DOMAIN_ID`` and discovery settings, so that other ROS 2 tools (``ros2 topic
echo``, Foxglove) on that domain see the pipeline.

Children run in their own session (a Ctrl-C in the terminal reaches only the runner, which then
stops them in order: the nodes, then the recorder, so the bag holds their last messages) and get
SIGTERM from the kernel if the runner dies (``PR_SET_PDEATHSIG``). Exit status: 0 when every
process exited 0 and the bag (if recorded) was summarised; 1 otherwise (a node died, a reset
failed, no task_status arrived); 2 for a usage error.
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import importlib.util
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

from we_bringup.errors import BringupError
from we_bringup.pipeline import (
    LIVE_SCENE_CAMERA,
    OPERATORS,
    RECORDER,
    RESET_ORDER,
    NodeDescription,
    ParameterValue,
    Pipeline,
    format_parameter_value,
)
from we_bringup.stop_signal import StopFlag

__all__ = [
    "DEFAULT_OUT",
    "PROG",
    "ExitReport",
    "PreparedRun",
    "ProcessCommand",
    "ProcessGroup",
    "RunOptions",
    "find_executable",
    "find_params_file",
    "main",
    "node_command",
    "options_from_args",
    "parse_args",
    "prepare",
]

PROG = "we_pipeline"
DEFAULT_OUT = Path("out/pipeline")
SIGINT_TIMEOUT_S = 15.0  # a node shuts down in well under a second; MediaPipe may take a few
SIGTERM_TIMEOUT_S = 5.0
SIGKILL_TIMEOUT_S = 5.0
POLL_S = 0.05
_PR_SET_PDEATHSIG = 1
# The simulated operator and arm share the simulation's clock; a person's hand is real time.
DEFAULT_CLOCK = {"model": "sim", "hand": "wall"}
FIRST_STATUS_TIMEOUT_S = 120.0  # PyBullet, MediaPipe and DDS discovery on a loaded 2-core machine
RESET_TIMEOUT_S = 10.0
# Nodes with a ``seed`` parameter (the run's base seed: episode k's seeds are
# we_common.episode_seeds(seed, k), the offline evaluation's), which --seed sets.
SEEDED_NODES = ("sim_robot", "robot_policy", "sim_operator")


# ---------------------------------------------------------------------- command lines


@dataclass(frozen=True, slots=True)
class ProcessCommand:
    """One process: its label, what it runs, and the parameters its command line sets."""

    label: str
    package: str
    executable: str
    argv: tuple[str, ...]
    params_files: tuple[Path, ...]
    parameters: Mapping[str, ParameterValue]


def _ament(function_name: str, package: str) -> Path | None:
    """An ament_index_python lookup, None when the package is not in an ament index."""
    try:
        from ament_index_python import packages
    except ImportError:
        return None
    try:
        return Path(getattr(packages, function_name)(package))
    except (LookupError, OSError, ValueError):  # not indexed, or AMENT_PREFIX_PATH unset
        return None


def find_executable(package: str, executable: str) -> Path:
    """``<prefix>/lib/<package>/<executable>`` of the ament index, else this interpreter's
    directory, else ``PATH``; :class:`BringupError` when none has it."""
    prefix = _ament("get_package_prefix", package)
    candidates = [prefix / "lib" / package / executable] if prefix is not None else []
    candidates.append(Path(sys.executable).parent / executable)
    for candidate in candidates:
        if candidate.is_file() and os.access(candidate, os.X_OK):
            return candidate
    found = shutil.which(executable)
    if found is not None:
        return Path(found)
    raise BringupError(
        f"no executable {executable!r} of package {package!r}: not in the ament index, not in "
        f"{Path(sys.executable).parent}, not on PATH (install the package: make setup, or "
        "colcon build and source install/setup.bash)"
    )


def find_params_file(package: str, filename: str) -> Path:
    """``<share>/<package>/config/<filename>`` of the ament index, else ``config/<filename>``
    beside the package's source (an editable install), else in the share directory of the
    install prefix the package was imported from (a colcon install that was not sourced)."""
    share = _ament("get_package_share_directory", package)
    candidates = [share / "config" / filename] if share is not None else []
    spec = importlib.util.find_spec(package)
    if spec is not None and spec.submodule_search_locations:
        module_dir = Path(next(iter(spec.submodule_search_locations)))
        candidates.append(module_dir.parent / "config" / filename)
        # <prefix>/lib/pythonX.Y/site-packages/<package>: the prefix is four levels up.
        if len(module_dir.parents) > 3:
            prefix = module_dir.parents[3]
            candidates.append(prefix / "share" / package / "config" / filename)
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    raise BringupError(
        f"no parameter file {filename!r} of package {package!r} (looked in "
        f"{', '.join(str(c) for c in candidates) or 'nowhere: the package is not installed'})"
    )


def node_command(
    node: NodeDescription,
    arguments: Mapping[str, str],
    *,
    namespace: str,
    placeholders: Mapping[str, str] | None = None,
    extra_parameters: Mapping[str, ParameterValue] | None = None,
) -> ProcessCommand:
    """The command line of ``node``: ``EXE [ARGS] --ros-args -r __ns:=NS [-r __node:=NAME]
    [--params-file FILE] [-p NAME:=VALUE ...] [-r FROM:=TO ...]``, as ``ros2 run`` passes it.

    ``arguments`` are the launch argument values; ``placeholders`` fill the node's positional
    arguments; ``extra_parameters`` come after the description's own overrides (and win).
    """
    try:
        words = [a.format(**(placeholders or {})) for a in node.arguments]
    except KeyError as err:
        raise BringupError(
            f"{node.label}: no value for the placeholder {err} of its arguments"
        ) from err
    ros_args = ["--ros-args", "-r", f"__ns:={namespace}"]
    if node.name is not None:
        ros_args += ["-r", f"__node:={node.name}"]
    files = ()
    if node.params_file is not None:
        files = (find_params_file("we_bringup", node.params_file),)
        ros_args += ["--params-file", str(files[0])]
    parameters = node.resolved_parameters(arguments)
    parameters.update(extra_parameters or {})
    for name, value in parameters.items():
        ros_args += ["-p", f"{name}:={format_parameter_value(value)}"]
    for source, target in node.remaps:
        ros_args += ["-r", f"{source}:={target}"]
    executable = find_executable(node.package, node.executable)
    return ProcessCommand(
        label=node.label,
        package=node.package,
        executable=node.executable,
        argv=(str(executable), *words, *ros_args),
        params_files=files,
        parameters=parameters,
    )


# ---------------------------------------------------------------------- processes


@dataclass(frozen=True, slots=True)
class ExitReport:
    """How a process ended: ``returncode`` (negative: killed by that signal), the last signal
    the stop had to send (``SIGINT``, or ``SIGTERM``/``SIGKILL`` after a timeout; None when it
    had exited already) and the seconds from that first signal to its exit."""

    label: str
    returncode: int
    signal_sent: str | None
    stop_seconds: float | None

    @property
    def clean(self) -> bool:
        """Exit status 0 after at most a SIGINT."""
        return self.returncode == 0 and self.signal_sent in (None, "SIGINT")

    def describe(self) -> str:
        status = (
            f"killed by {signal.Signals(-self.returncode).name}"
            if self.returncode < 0
            else f"exit status {self.returncode}"
        )
        if self.signal_sent is None:
            return f"{self.label}: {status} (had exited before the stop)"
        return f"{self.label}: {status} after {self.signal_sent}, {self.stop_seconds:.2f} s"


def _die_with_parent() -> None:
    """In the child, before exec: SIGTERM when the runner dies (Linux; elsewhere a no-op)."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


class ProcessGroup:
    """Starts, signals, restarts and stops the processes of ``commands``; a context manager
    whose exit stops whatever still runs (:meth:`stop`).

    Each process writes stdout and stderr to ``log_dir/<label>.log`` (appended on a restart).
    ``env`` is the whole environment of the children (pass all of it: the ROS wheels'
    bootstrapper needs ``LD_LIBRARY_PATH`` beside its marker variable). Only the processes
    started here are ever signalled, by their process id.
    """

    def __init__(
        self, commands: Sequence[ProcessCommand], *, env: Mapping[str, str], log_dir: Path
    ) -> None:
        labels = [c.label for c in commands]
        if len(set(labels)) != len(labels):
            raise BringupError(f"process labels repeat: {labels}")
        self.commands = {c.label: c for c in commands}
        self.env = {**env, "PYTHONUNBUFFERED": "1"}
        self.log_dir = log_dir
        self._processes: dict[str, subprocess.Popen[bytes]] = {}
        self._logs: dict[str, IO[bytes]] = {}
        self.started_at: dict[str, float] = {}  # time.monotonic() of each (re)start
        self.history: list[ExitReport] = []  # processes that ended before a stop (killed, ...)

    # -- queries ----------------------------------------------------------------------------------

    def log_path(self, label: str) -> Path:
        return self.log_dir / f"{label}.log"

    def process(self, label: str) -> subprocess.Popen[bytes]:
        """The running (or last) process of ``label``."""
        if label not in self._processes:
            raise BringupError(f"process {label!r} was not started (known: {list(self.commands)})")
        return self._processes[label]

    def running(self) -> list[str]:
        """The labels whose process has not exited."""
        return [label for label, p in self._processes.items() if p.poll() is None]

    def exited(self) -> dict[str, int]:
        """Label to exit status of the processes that have exited (and not been restarted)."""
        return {label: p.returncode for label, p in self._processes.items() if p.poll() is not None}

    # -- starting ---------------------------------------------------------------------------------

    def start(self, labels: Iterable[str] | None = None) -> None:
        """Start ``labels`` (default: every command, in order)."""
        for label in labels if labels is not None else list(self.commands):
            self._start(label)

    def _start(self, label: str) -> subprocess.Popen[bytes]:
        if label not in self.commands:
            raise BringupError(f"no process {label!r} (known: {', '.join(self.commands)})")
        old = self._processes.get(label)
        if old is not None and old.poll() is None:
            raise BringupError(f"process {label!r} runs already (pid {old.pid})")
        self.log_dir.mkdir(parents=True, exist_ok=True)
        log = self._logs.get(label)
        if log is None:
            log = self._logs[label] = open(self.log_path(label), "ab")  # noqa: SIM115
        command = self.commands[label]
        log.write(f"\n=== {time.strftime('%H:%M:%S')} {' '.join(command.argv)}\n".encode())
        log.flush()
        process = subprocess.Popen(
            command.argv,
            env=self.env,
            stdin=subprocess.DEVNULL,
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
            preexec_fn=_die_with_parent,
        )
        self._processes[label] = process
        self.started_at[label] = time.monotonic()
        return process

    def restart(self, label: str) -> subprocess.Popen[bytes]:
        """Start ``label`` again with the same command (its previous process must have ended)."""
        old = self.process(label)
        if old.poll() is None:
            raise BringupError(f"process {label!r} still runs (pid {old.pid}); stop it first")
        self.history.append(ExitReport(label, old.returncode, None, None))
        return self._start(label)

    # -- signals ----------------------------------------------------------------------------------

    def kill(self, label: str, sig: int = signal.SIGKILL, timeout_s: float = 10.0) -> int:
        """Send ``sig`` to ``label`` and wait (at most ``timeout_s``) for it to exit; its status."""
        process = self.process(label)
        if process.poll() is None:
            process.send_signal(sig)
        try:
            return process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired as err:
            raise BringupError(
                f"{label} (pid {process.pid}) still runs {timeout_s} s after "
                f"{signal.Signals(sig).name}"
            ) from err

    def stop(
        self,
        labels: Iterable[str] | None = None,
        *,
        sigint_timeout_s: float = SIGINT_TIMEOUT_S,
        sigterm_timeout_s: float = SIGTERM_TIMEOUT_S,
        report=print,
    ) -> list[ExitReport]:
        """Stop ``labels`` (default: all) together: SIGINT, then SIGTERM to those still running
        after ``sigint_timeout_s``, then SIGKILL after ``sigterm_timeout_s`` more; ``report``
        (default ``print``) is told of every escalation. One report per process, in order."""
        chosen = [label for label in (labels if labels is not None else self._processes)]
        processes = {label: self.process(label) for label in chosen}
        sent: dict[str, str | None] = {}
        signalled_at: dict[str, float] = {}
        exited_at: dict[str, float] = {}
        for label, process in processes.items():
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
                sent[label], signalled_at[label] = "SIGINT", time.monotonic()
            else:
                sent[label] = None
        for sig, timeout in (
            (signal.SIGTERM, sigint_timeout_s),
            (signal.SIGKILL, sigterm_timeout_s),
            (None, SIGKILL_TIMEOUT_S),
        ):
            deadline = time.monotonic() + timeout
            while time.monotonic() < deadline:
                for label, process in processes.items():
                    if label not in exited_at and process.poll() is not None:
                        exited_at[label] = time.monotonic()
                if all(p.poll() is not None for p in processes.values()):
                    break
                time.sleep(POLL_S)
            alive = [label for label, p in processes.items() if p.poll() is None]
            if not alive:
                break
            if sig is None:
                report(f"{PROG}: {', '.join(alive)} did not exit even after SIGKILL")
                break
            report(
                f"{PROG}: {', '.join(alive)} still running {timeout:g} s after "
                f"{sent[alive[0]]}: sending {sig.name}"
            )
            for label in alive:
                processes[label].send_signal(sig)
                sent[label] = sig.name
        reports = []
        for label, process in processes.items():
            returncode = process.poll()
            end = exited_at.get(label, time.monotonic())
            start = signalled_at.get(label)
            reports.append(
                ExitReport(
                    label,
                    returncode if returncode is not None else -int(signal.SIGKILL),
                    sent[label],
                    None if start is None else end - start,
                )
            )
        return reports

    def close(self) -> list[ExitReport]:
        """Stop every process still running, close the logs; the stop's reports."""
        try:
            running = self.running()
            return self.stop(running) if running else []
        finally:
            for log in self._logs.values():
                log.close()
            self._logs.clear()

    def __enter__(self) -> ProcessGroup:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# ---------------------------------------------------------------------- a run


@dataclass(frozen=True, slots=True)
class RunOptions:
    """What ``we_pipeline`` runs (its command-line options)."""

    out: Path = DEFAULT_OUT
    operator: str = "model"  # a key of we_bringup.pipeline.OPERATORS
    video: str | None = None  # a video file, image folder or camera index; None: generate one
    hands: Path | None = None  # photographs for the generated video (default: ../shared/...)
    mode: str = "we"
    loop: bool = True
    gui: bool = False
    use_sim_time: bool = False
    record: bool = True
    isolate: bool = True
    overwrite: bool = False
    parameters: Mapping[str, Mapping[str, ParameterValue]] = field(default_factory=dict)
    video_seconds: float = 4.0
    episodes: int | None = None  # stop after this many episodes ended (None: no such bound)
    seed: int | None = None  # the base seed of sim_robot, robot_policy, sim_operator
    scene_video: bool = True  # write episodes.mp4 (rendered from the bag after the run)
    live_camera: bool = False  # episodes.mp4 from sim_robot's camera during the run instead
    plots: bool = True  # draw plots/episode_<k>.png from the bag

    @property
    def pipeline(self) -> Pipeline:
        try:
            return OPERATORS[self.operator]
        except KeyError as err:
            raise BringupError(
                f"unknown operator {self.operator!r} (one of {', '.join(OPERATORS)})"
            ) from err


@dataclass(frozen=True, slots=True)
class PreparedRun:
    """Everything a run needs before its first process starts."""

    commands: tuple[ProcessCommand, ...]  # the recorder (if any) first, then the nodes
    env: dict[str, str]
    out: Path
    bag: Path | None
    log_dir: Path
    video_source: str | None  # what hand_tracker reads (None: no hand_tracker)
    video: object | None  # we_bringup.video.HandVideo when generated
    domain_id: int | None
    pipeline: Pipeline | None = None

    @property
    def node_labels(self) -> list[str]:
        return [c.label for c in self.commands if c.label != RECORDER.label]

    @property
    def recorder_label(self) -> str | None:
        return RECORDER.label if any(c.label == RECORDER.label for c in self.commands) else None


def _prepare_out(options: RunOptions) -> tuple[Path, Path | None]:
    out = options.out
    out.mkdir(parents=True, exist_ok=True)
    bag = out / "bag" if options.record else None
    if bag is not None and bag.exists():
        if not options.overwrite:
            raise BringupError(
                f"the bag {str(bag)!r} of an earlier run exists; pass --overwrite to replace it "
                "or --out DIR for another directory"
            )
        shutil.rmtree(bag)
    logs = out / "logs"
    if logs.is_dir() and options.overwrite:
        shutil.rmtree(logs)
    return out, bag


def prepare(
    options: RunOptions,
    pipeline: Pipeline | None = None,
    *,
    environ: Mapping[str, str] | None = None,
) -> PreparedRun:
    """Resolve ``options`` into command lines and an environment (isolated unless asked not to);
    generates the hand video when the pipeline has a video node and ``options.video`` is None.
    ``pipeline`` defaults to the one of ``options.operator``."""
    if pipeline is None:
        pipeline = options.pipeline
    env = dict(os.environ if environ is None else environ)
    domain = None
    if options.isolate:
        from we_common.dds import isolate

        domain = isolate(env).domain_id
    unknown = sorted(set(options.parameters) - {n.label for n in pipeline.nodes})
    if unknown:
        raise BringupError(
            f"--param for unknown node(s) {unknown} (nodes: "
            f"{', '.join(n.label for n in pipeline.nodes)})"
        )
    out, bag = _prepare_out(options)
    video = None
    source = None
    if pipeline.video_node is None:
        pass
    elif options.video is None:
        from we_bringup.video import make_hand_video

        video = make_hand_video(out / "hand.avi", options.hands, seconds=options.video_seconds)
        source = str(video.path)
    else:
        source = options.video
    labels = {n.label for n in pipeline.nodes}
    seeded = {}
    if options.seed is not None:
        seeded = {label: {"seed": options.seed} for label in SEEDED_NODES if label in labels}
    arguments = pipeline.argument_values(
        **{
            "mode": options.mode,
            **({pipeline.video_argument: source} if source is not None else {}),
            "loop": str(options.loop).lower(),
            "gui": str(options.gui).lower(),
            "use_sim_time": str(options.use_sim_time).lower(),
        }
    )
    commands = [
        node_command(
            node,
            arguments,
            namespace=pipeline.namespace,
            extra_parameters={
                **(LIVE_SCENE_CAMERA if options.live_camera and node.label == "sim_robot" else {}),
                **seeded.get(node.label, {}),
                **options.parameters.get(node.label, {}),
            },
        )
        for node in pipeline.nodes
    ]
    if bag is not None:
        recorder = node_command(
            RECORDER,
            arguments,
            namespace=pipeline.namespace,
            placeholders={"bag": str(bag)},
            extra_parameters={"use_sim_time": True} if options.use_sim_time else None,
        )
        commands.insert(0, recorder)
    return PreparedRun(
        commands=tuple(commands),
        env=env,
        out=out,
        bag=bag,
        log_dir=out / "logs",
        video_source=source,
        video=video,
        domain_id=domain,
        pipeline=pipeline,
    )


def _log_tail(path: Path, lines: int = 15) -> str:
    try:
        text = path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError:
        return "    (no log)"
    return "\n".join(f"    {line}" for line in text[-lines:])


def _announce(prepared: PreparedRun) -> None:
    if prepared.domain_id is not None:
        print(f"{PROG}: DDS isolated: ROS_DOMAIN_ID={prepared.domain_id}, localhost only")
    if prepared.video is not None:
        video = prepared.video
        tracked = getattr(video, "tracked_fraction", None)
        origin = getattr(video, "photograph", None) or "synthetic frames without a hand"
        print(
            f"{PROG}: hand video {prepared.video_source} from {origin}"
            + ("" if tracked is None else f" (MediaPipe tracks a hand in {tracked:.0%} of frames)")
        )


def _reset_services(pipeline: Pipeline) -> list[str]:
    labels = {n.label for n in pipeline.nodes}
    ns = pipeline.namespace.rstrip("/")
    return [f"{ns}/{label}/reset" for label in RESET_ORDER if label in labels]


@dataclass
class _Watch:
    """What the run loop saw: the ended episodes and why it stopped."""

    records: list = field(default_factory=list)
    died: dict[str, int] = field(default_factory=dict)
    error: str | None = None


def _watch(
    group: ProcessGroup,
    supervisor,
    options: RunOptions,
    duration_s: float | None,
    stop_flag: StopFlag,
    services: Sequence[str],
) -> _Watch:
    """The run loop: progress lines, resets between episodes, until the episodes, the duration,
    a signal, a node's death or an error ends it."""
    from we_bringup.episodes import format_progress

    watch = _Watch()
    started = time.monotonic()
    while not stop_flag:
        watch.died = group.exited()
        if watch.died:
            return watch
        if supervisor.error is not None:
            watch.error = f"the episode supervisor failed: {supervisor.error}"
            return watch
        for record in supervisor.ended():
            watch.records.append(record)
            print(f"{PROG}: {format_progress(record, options.episodes, options.mode)}", flush=True)
            if options.episodes is not None and len(watch.records) >= options.episodes:
                return watch
            try:
                supervisor.reset(services, RESET_TIMEOUT_S)
            except BringupError as err:
                watch.error = str(err)
                return watch
        elapsed = time.monotonic() - started
        if duration_s is not None and elapsed >= duration_s:
            return watch
        if supervisor.statuses == 0 and elapsed > FIRST_STATUS_TIMEOUT_S:
            watch.error = f"no task_status from sim_robot in {FIRST_STATUS_TIMEOUT_S:g} s"
            return watch
        stop_flag.sleep(0.1)
    return watch


def run(options: RunOptions, duration_s: float | None, *, stop_flag: StopFlag) -> int:
    """The whole run of ``we_pipeline``; its exit status."""
    prepared = prepare(options)
    _announce(prepared)
    if stop_flag:
        print(f"{PROG}: stopped before the start")
        return 0
    pipeline = prepared.pipeline or options.pipeline
    from we_bringup.supervisor import EpisodeSupervisor

    scene_video = prepared.out / "episodes.mp4" if options.scene_video else None
    if scene_video is not None and scene_video.exists():
        scene_video.unlink()
    live_video = scene_video if options.live_camera else None
    supervisor = EpisodeSupervisor(
        pipeline.namespace,
        prepared.env,
        mode=options.mode,
        video=live_video,
        use_sim_time=options.use_sim_time,
    )
    labels = ", ".join(c.label for c in prepared.commands)
    print(f"{PROG}: starting {labels}; logs in {prepared.log_dir}")
    reports: list[ExitReport] = []
    watch = _Watch()
    try:
        with ProcessGroup(prepared.commands, env=prepared.env, log_dir=prepared.log_dir) as group:
            try:
                group.start()
                pids = ", ".join(f"{label} {group.process(label).pid}" for label in group.commands)
                print(f"{PROG}: process ids: {pids}")
                what = [f"{options.episodes} episodes"] if options.episodes is not None else []
                what += [f"{duration_s:g} s"] if duration_s is not None else []
                print(f"{PROG}: running {' or '.join(what) or 'until Ctrl-C'} ({options.mode})")
                watch = _watch(
                    group, supervisor, options, duration_s, stop_flag, _reset_services(pipeline)
                )
                if watch.died:
                    for label, code in watch.died.items():
                        print(
                            f"{PROG}: error: {label} died during the run ({_status_text(code)}); "
                            "stopping the rest, the bag so far is kept",
                            file=sys.stderr,
                        )
                elif watch.error is not None:
                    print(f"{PROG}: error: {watch.error}; stopping", file=sys.stderr)
                elif stop_flag:
                    print(f"{PROG}: {stop_flag.signal_name or 'signal'} received: stopping")
                nodes = list(prepared.node_labels)
                print(f"{PROG}: stopping {', '.join(nodes)} (SIGINT)")
                reports += group.stop(nodes)
                if prepared.recorder_label is not None:
                    reports += group.stop([prepared.recorder_label])
            finally:
                reports += group.close()
    finally:
        supervisor.close()
    print(f"{PROG}: exit statuses")
    for report in reports:
        print(f"  {report.describe()}")
    failed = [r for r in reports if not r.clean]
    for report in failed:
        print(
            f"{PROG}: last lines of {group.log_path(report.label)}:\n"
            f"{_log_tail(group.log_path(report.label))}"
        )
    status = 1 if failed or watch.died or watch.error else 0
    outputs: dict[str, object] = {}
    video = supervisor.video
    if scene_video is not None and video is None:
        video = _render(prepared.bag, scene_video, options.mode, pipeline.namespace)
    if video is not None and video.frames_written:
        outputs["video"] = str(video.path)
        print(
            f"{PROG}: video of {video.episodes_written} episode(s), "
            f"{video.frames_written} frames: {video.path}"
        )
    if prepared.bag is not None:
        if options.plots and watch.records:
            outputs["plots"] = _plot(prepared.bag, prepared.out / "plots", pipeline.namespace)
        status = max(
            status,
            _summarize(
                prepared.bag,
                prepared.out / "summary.json",
                reports,
                records=watch.records,
                extra={"outputs": outputs, "mode": options.mode, "operator": options.operator},
            ),
        )
    return status


def _status_text(code: int) -> str:
    if code < 0:
        return f"killed by {signal.Signals(-code).name}"
    return f"exit status {code}"


def _render(bag: Path | None, path: Path, mode: str, namespace: str):
    """The episodes' video rendered from ``bag`` (an EpisodeVideo), or None with a warning."""
    if bag is None:
        print(f"{PROG}: warning: no episodes.mp4 without a bag (--no-record)", file=sys.stderr)
        return None
    from we_bringup.episode_render import render_episodes

    print(f"{PROG}: rendering the episodes' video from the bag", flush=True)
    try:
        return render_episodes(bag, path, mode, namespace)
    except BringupError as err:
        print(f"{PROG}: warning: no episode video: {err}", file=sys.stderr)
        return None


def _plot(bag: Path, folder: Path, namespace: str) -> list[str]:
    from we_bringup.episode_plot import plot_episodes

    try:
        paths = plot_episodes(bag, folder, namespace)
    except BringupError as err:
        print(f"{PROG}: warning: no episode plot: {err}", file=sys.stderr)
        return []
    for path in paths:
        print(f"{PROG}: episode plot {path}")
    return [str(p) for p in paths]


def _summarize(
    bag: Path,
    json_path: Path | None,
    reports: Sequence[ExitReport] = (),
    *,
    records: Sequence = (),
    extra: Mapping[str, object] | None = None,
) -> int:
    from we_bringup.episodes import episode_entries
    from we_bringup.summary import format_summary, summarize_bag

    try:
        summary = summarize_bag(bag)
    except BringupError as err:
        print(f"{PROG}: error: cannot summarise {bag}: {err}", file=sys.stderr)
        return 1
    print(format_summary(summary))
    if json_path is not None:
        data = summary.to_dict()
        data["task_status"] = data.pop("episodes")
        data["episodes"] = episode_entries(summary.episodes, records)
        data["processes"] = [
            {
                "label": r.label,
                "returncode": r.returncode,
                "signal_sent": r.signal_sent,
                "stop_seconds": r.stop_seconds,
            }
            for r in reports
        ]
        data.update(extra or {})
        json_path.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n", encoding="utf-8")
        print(f"{PROG}: summary written to {json_path}")
    return 0


# ---------------------------------------------------------------------- command line


def _parameter_override(text: str) -> tuple[str, str, ParameterValue]:
    node, sep, rest = text.partition(":")
    name, sep2, value = rest.partition(":=")
    if not (sep and sep2 and node and name):
        raise argparse.ArgumentTypeError(f"{text!r} is not NODE:NAME:=VALUE")
    import yaml

    try:
        parsed = yaml.safe_load(value) if value else ""
    except yaml.YAMLError as err:
        raise argparse.ArgumentTypeError(f"{text!r}: VALUE is not YAML: {err}") from err
    if isinstance(parsed, list):
        parsed = tuple(parsed)
    if not isinstance(parsed, bool | int | float | str | tuple):
        raise argparse.ArgumentTypeError(f"{text!r}: VALUE must be a scalar or a list")
    return node, name, parsed


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from err
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be positive")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from err
    return value


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog=PROG,
        description=(
            "Run the WE-Filter pipeline (an operator: the simulated one or hand_tracker; "
            "robot_policy, we_filter, sim_robot in /teleop) as separate processes, episode after "
            "episode, record every topic into a rosbag2 bag, stop them cleanly and print a "
            "summary, a video and plots of the episodes."
        ),
    )
    parser.add_argument(
        "--operator",
        choices=tuple(OPERATORS),
        default="model",
        help="model: the simulated operator node (default); hand: hand_tracker on --video, "
        "--camera, or a video generated from the hand photographs",
    )
    parser.add_argument(
        "--episodes",
        type=_positive_int,
        default=None,
        help="stop after N episodes have ended (the nodes reset between episodes, episode k "
        "with the seeds of the offline evaluation's episode k)",
    )
    parser.add_argument(
        "--duration", type=_positive, default=None, help="seconds to run (default: until Ctrl-C)"
    )
    parser.add_argument(
        "--seed",
        type=_positive_int,
        default=None,
        help="base seed of sim_robot, robot_policy and sim_operator: episode k takes the seeds "
        "of the offline evaluation's episode k of we_eval --seed S (default: their parameter "
        "files')",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=DEFAULT_OUT,
        help=f"output directory: bag/, logs/, episodes.mp4, plots/, summary.json (default "
        f"{DEFAULT_OUT})",
    )
    parser.add_argument(
        "--overwrite", action="store_true", help="replace the bag and logs of an earlier run"
    )
    source = parser.add_mutually_exclusive_group()
    source.add_argument(
        "--video",
        default=None,
        help="hand input (--operator hand): a video file or an image folder "
        "(default: a video generated from the hand photographs)",
    )
    source.add_argument(
        "--camera",
        type=_positive_int,
        default=None,
        metavar="INDEX",
        help="hand input (--operator hand): the webcam of this device index",
    )
    parser.add_argument(
        "--hands",
        type=Path,
        default=None,
        help="folder of hand photographs for the generated video "
        "(default ../shared/data/hands/four beside the repository)",
    )
    parser.add_argument(
        "--mode", default="we", help="filter mode (we, mda, ocip_robot, passthrough)"
    )
    parser.add_argument(
        "--no-loop", dest="loop", action="store_false", help="play the video once, do not loop"
    )
    parser.add_argument("--gui", action="store_true", help="open the PyBullet window")
    parser.add_argument(
        "--clock",
        choices=("sim", "wall"),
        default=None,
        help="sim: sim_robot publishes /clock and every node follows it, so a machine too slow "
        "for real time slows the whole loop alike instead of the arm alone (default with "
        "--operator model); wall: every node on the system clock (default with --operator hand: "
        "a person acts in real time)",
    )
    parser.add_argument(
        "--use-sim-time",
        dest="clock",
        action="store_const",
        const="sim",
        help="the same as --clock sim",
    )
    parser.add_argument(
        "--param",
        action="append",
        type=_parameter_override,
        default=[],
        metavar="NODE:NAME:=VALUE",
        help="one more parameter override (after the node's YAML file), e.g. "
        "we_filter:human_timeout_s:=0.3; repeatable",
    )
    parser.add_argument("--no-record", dest="record", action="store_false", help="no bag")
    parser.add_argument(
        "--no-scene-video",
        dest="scene_video",
        action="store_false",
        help="no episodes.mp4 (by default rendered from the bag after the run)",
    )
    parser.add_argument(
        "--live-camera",
        action="store_true",
        help="episodes.mp4 from sim_robot's camera during the run (320x240 at 10 Hz; costs "
        "the simulation real time on a small machine) instead of from the bag",
    )
    parser.add_argument(
        "--no-isolate",
        dest="isolate",
        action="store_false",
        help="keep the environment's ROS_DOMAIN_ID and discovery range (default: a private "
        "domain, localhost only)",
    )
    parser.add_argument(
        "--summarize",
        type=Path,
        default=None,
        metavar="BAG",
        help="only print the summary of an existing bag",
    )
    return parser.parse_args(argv)


@contextlib.contextmanager
def _quiet_stderr():
    """File descriptor 2 on /dev/null meanwhile (C libraries write there directly)."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def check_video(source: str) -> None:
    """A ``--video`` that hand_tracker can read: an image folder with an image, or a file OpenCV
    decodes a frame of; else :class:`BringupError` naming it."""
    path = Path(source)
    if path.is_dir():
        from we_bringup.video import IMAGE_SUFFIXES

        if not any(p.suffix.lower() in IMAGE_SUFFIXES for p in path.iterdir()):
            raise BringupError(f"--video {source!r}: the folder holds no .jpg or .png image")
        return
    if not path.is_file():
        raise BringupError(f"--video {source!r}: no such file or folder")
    import cv2

    with _quiet_stderr():  # FFmpeg's own complaint ("moov atom not found"): ours names the file
        capture = cv2.VideoCapture(str(path))
        try:
            ok = capture.isOpened() and capture.read()[0]
        finally:
            capture.release()
    if not ok:
        raise BringupError(f"--video {source!r}: OpenCV cannot decode a frame of it")


def _usage_problem(args: argparse.Namespace) -> str | None:
    """Why the arguments cannot run (one line), checked before anything starts; else None."""
    if args.episodes is not None and args.episodes < 1:
        return f"--episodes {args.episodes}: the run needs at least 1 episode"
    if args.seed is not None and args.seed < 0:
        return f"--seed {args.seed}: a seed is >= 0"
    if args.camera is not None and args.camera < 0:
        return f"--camera {args.camera}: a device index is >= 0"
    if args.operator != "hand" and (args.video is not None or args.camera is not None):
        given = "--video" if args.video is not None else "--camera"
        return f"{given} is the hand tracker's input: it needs --operator hand"
    if args.video is not None and not args.video.strip().isdigit():
        try:
            check_video(args.video)
        except BringupError as err:
            return str(err)
    return None


def options_from_args(args: argparse.Namespace) -> RunOptions:
    """The :class:`RunOptions` of parsed (and checked) arguments."""
    parameters: dict[str, dict[str, ParameterValue]] = {}
    for node, name, value in args.param:
        parameters.setdefault(node, {})[name] = value
    return RunOptions(
        out=args.out,
        operator=args.operator,
        video=str(args.camera) if args.camera is not None else args.video,
        hands=args.hands,
        mode=args.mode,
        loop=args.loop,
        gui=args.gui,
        use_sim_time=(args.clock or DEFAULT_CLOCK[args.operator]) == "sim",
        record=args.record,
        isolate=args.isolate,
        overwrite=args.overwrite,
        parameters=parameters,
        episodes=args.episodes,
        seed=args.seed,
        scene_video=args.scene_video,
        live_camera=args.live_camera,
    )


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    if args.summarize is not None:
        return _summarize(args.summarize, None)
    problem = _usage_problem(args)
    if problem is not None:
        print(f"{PROG}: error: {problem}", file=sys.stderr)
        return 2
    options = options_from_args(args)
    stop_flag = StopFlag.install()
    try:
        return run(options, args.duration, stop_flag=stop_flag)
    except BringupError as err:
        print(f"{PROG}: error: {err}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
