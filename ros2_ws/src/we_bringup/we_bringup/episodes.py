"""Episodes of a live run, without ROS: when one ends, its outcome, and Eq. 7 and Eq. 8 over it.

``we_pipeline --episodes N`` watches sim_robot's ``task_status`` (a JSON object per control tick:
``episode``, ``seed``, ``elapsed``, ``success``, ``failed``, ``failure_reason``, ...) and the
operator's and the filter's commands. :class:`EpisodeTracker` is the state of that watch, a named
state with one transition table (:data:`TRANSITIONS`):

========== ====================================================== ==========
state      event                                                  next
========== ====================================================== ==========
WAITING    a status of an episode that is not done                RUNNING
RUNNING    a status of that episode that is done (success/failure) ENDED
ENDED      a status of a later episode that is not done           RUNNING
========== ====================================================== ==========

In ENDED the runner resets the nodes (their ``~/reset`` services); statuses of the ended episode
keep arriving until sim_robot has reset, and change nothing. Steps count only in RUNNING.

A step is one filter step (:class:`StepPairer`): the filter steps once per human twist and
stamps its output when it received it, so each filtered twist answers the newest unanswered
human twist stamped at or before it. ``u_H`` is that human twist with the operator's gripper
command of the same step, ``u_con`` the filtered twist with the filter's last gripper command
(7-D, the action of the paper and of the offline evaluation). A filtered twist with no
unanswered human twist before it (a dead-man ramp, a zero after a timeout) is no step; a human
twist passed over by a later answer is counted as ``unanswered``. Eq. 7 and Eq. 8 of an episode
come from :mod:`we_common.action_metrics`, the functions the offline evaluation scores its
episodes with.
"""

from __future__ import annotations

import enum
import math
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from we_common.action_metrics import action_acceptance, mean_cosine_distance

from we_bringup.errors import BringupError

__all__ = [
    "TRANSITIONS",
    "EpisodeRecord",
    "EpisodeState",
    "EpisodeTracker",
    "StepPairer",
    "episode_entries",
    "format_progress",
]

FloatArray = npt.NDArray[np.float64]
_MAX_PENDING = 100  # human twists kept for an answer (3 s at 30 Hz)


class EpisodeState(enum.Enum):
    WAITING = "waiting"  # no status of a running episode seen yet
    RUNNING = "running"
    ENDED = "ended"  # the episode is done; waiting for the reset to show a new one


# (state, event) -> next state; events: "running" (status of a new, not done episode), "done"
# (status of the current episode, done).
TRANSITIONS: Mapping[tuple[EpisodeState, str], EpisodeState] = {
    (EpisodeState.WAITING, "running"): EpisodeState.RUNNING,
    (EpisodeState.RUNNING, "done"): EpisodeState.ENDED,
    (EpisodeState.ENDED, "running"): EpisodeState.RUNNING,
}


@dataclass(frozen=True, slots=True)
class EpisodeRecord:
    """One ended episode of a live run.

    ``index`` counts the run's episodes from 0; ``episode`` and ``seed`` are sim_robot's.
    ``outcome`` is ``success`` or the failure reason (``timeout``, ``knocked_over``, ...), as the
    offline evaluation names it. ``duration_s`` is the simulated time the episode took
    (sim_robot's ``elapsed`` at its end), ``wall_s`` the wall-clock seconds from its first
    status to its last. ``steps`` filter steps scored, ``unanswered`` human twists without one.
    The metrics are NaN without a step.
    """

    index: int
    episode: int
    seed: int
    outcome: str
    duration_s: float
    wall_s: float
    steps: int
    unanswered: int
    cosine_distance_eq7: float
    action_acceptance_eq8: float

    @property
    def success(self) -> bool:
        return self.outcome == "success"

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second over the episode (sim_robot's pace)."""
        return self.duration_s / self.wall_s if self.wall_s > 0 else math.nan

    def to_dict(self) -> dict[str, Any]:
        """The record as summary.json's ``episodes`` entry (NaN as None: JSON has no NaN)."""

        def plain(value: float) -> float | None:
            return None if math.isnan(value) else value

        return {
            "index": self.index,
            "episode": self.episode,
            "seed": self.seed,
            "outcome": self.outcome,
            "duration_s": self.duration_s,
            "wall_s": self.wall_s,
            "real_time_factor": plain(self.real_time_factor),
            "steps": self.steps,
            "unanswered": self.unanswered,
            "cosine_distance_eq7": plain(self.cosine_distance_eq7),
            "action_acceptance_eq8": plain(self.action_acceptance_eq8),
        }


def _outcome(status: Mapping[str, Any]) -> str:
    if status.get("success"):
        return "success"
    return str(status.get("failure_reason") or "failure")


class StepPairer:
    """Pairs each filtered twist with the human twist it answers (see the module docstring).

    The filter stamps its output with its clock when it steps on a human twist (``output_stamp:
    now``), and every node shares one clock (the system's, or sim_robot's ``/clock``), so a
    filtered twist answers the newest unanswered human twist stamped at or before it. Matching
    by stamp rather than by arrival keeps the pairs right when this subscriber receives the
    filtered twist of step k after the human twist of step k + 1 (a loaded machine). Human twists
    older than the one answered were never answered (``unanswered``).
    """

    def __init__(self) -> None:
        self._pending: deque[tuple[int, FloatArray]] = deque()  # (stamp, u_H (7,)) unanswered
        self._human_gripper = 0.0
        self._filtered_gripper = 0.0
        self.unanswered = 0

    def on_human_twist(self, twist: Sequence[float], stamp_ns: int = 0) -> None:
        u_h = np.append(np.asarray(twist, dtype=np.float64), self._human_gripper)
        self._pending.append((int(stamp_ns), u_h))
        while len(self._pending) > _MAX_PENDING:
            self._pending.popleft()
            self.unanswered += 1

    def on_human_gripper(self, value: float) -> None:
        self._human_gripper = float(value)
        if self._pending:  # the gripper command of the latest human step
            self._pending[-1][1][6] = self._human_gripper

    def on_filtered_gripper(self, value: float) -> None:
        self._filtered_gripper = float(value)

    def on_filtered_twist(
        self, twist: Sequence[float], stamp_ns: int = 0
    ) -> tuple[FloatArray, FloatArray] | None:
        """``(u_H, u_con)`` (7,) of the step this filtered twist ends, or None (no step)."""
        answered = None
        while self._pending and self._pending[0][0] <= stamp_ns:
            if answered is not None:
                self.unanswered += 1
            answered = self._pending.popleft()
        if answered is None:
            return None
        u_con = np.append(np.asarray(twist, dtype=np.float64), self._filtered_gripper)
        return answered[1], u_con

    def take_unanswered(self) -> int:
        """The unanswered count since the last call."""
        count, self.unanswered = self.unanswered, 0
        return count


class EpisodeTracker:
    """The watch over the episodes (see the module docstring); ROS-free, fed plain data."""

    def __init__(self) -> None:
        self.state = EpisodeState.WAITING
        self.records: list[EpisodeRecord] = []
        self._episode: int | None = None  # sim_robot's episode number of the current one
        self._seed = 0
        self._started_wall_s = 0.0
        self._u_h: list[FloatArray] = []
        self._u_con: list[FloatArray] = []
        self._unanswered = 0

    def _go(self, event: str) -> None:
        try:
            self.state = TRANSITIONS[(self.state, event)]
        except KeyError as err:  # a bug of this module: the callers send only valid events
            raise BringupError(f"no transition from {self.state.value} on {event!r}") from err

    def on_status(self, status: Mapping[str, Any], wall_s: float) -> EpisodeRecord | None:
        """One ``task_status`` document at wall-clock time ``wall_s``; the record of the episode
        it ends, else None."""
        try:
            episode = int(status["episode"])
        except (KeyError, TypeError, ValueError) as err:
            raise BringupError(f"task_status without an integer episode: {status!r}") from err
        done = bool(status.get("success")) or bool(status.get("failed"))
        if self.state is EpisodeState.RUNNING:
            if episode != self._episode or not done:
                return None
            self._go("done")
            record = EpisodeRecord(
                index=len(self.records),
                episode=episode,
                seed=self._seed,
                outcome=_outcome(status),
                duration_s=float(status.get("elapsed", math.nan)),
                wall_s=wall_s - self._started_wall_s,
                steps=len(self._u_h),
                unanswered=self._unanswered,
                cosine_distance_eq7=self._metric(mean_cosine_distance),
                action_acceptance_eq8=self._metric(action_acceptance),
            )
            self.records.append(record)
            return record
        fresh = self._episode is None or episode > self._episode
        if not done and fresh:
            self._go("running")
            self._episode, self._seed = episode, int(status.get("seed", 0))
            self._started_wall_s = wall_s
            self._u_h, self._u_con, self._unanswered = [], [], 0
        return None

    def on_step(self, u_h: FloatArray, u_con: FloatArray, unanswered: int = 0) -> None:
        """One filter step (:meth:`StepPairer.on_filtered_twist`); kept only while running."""
        if self.state is EpisodeState.RUNNING:
            self._u_h.append(u_h)
            self._u_con.append(u_con)
            self._unanswered += unanswered

    @property
    def current_episode(self) -> int | None:
        """sim_robot's number of the episode running or last ended."""
        return self._episode

    def _metric(self, function) -> float:
        if not self._u_h:
            return math.nan
        return function(np.array(self._u_h), np.array(self._u_con), error=BringupError)


def format_progress(record: EpisodeRecord, total: int | None, mode: str) -> str:
    """The one progress line of an ended episode."""
    of = f"/{total}" if total is not None else ""

    def number(value: float) -> str:
        return "n/a" if math.isnan(value) else f"{value:.3f}"

    return (
        f"episode {record.index + 1}{of} ({mode}, seed {record.seed}): {record.outcome} in "
        f"{record.duration_s:.1f} s (wall {record.wall_s:.1f} s, {record.real_time_factor:.2f}x "
        f"real time), Eq. 7 cosine distance "
        f"{number(record.cosine_distance_eq7)}, Eq. 8 acceptance "
        f"{number(record.action_acceptance_eq8)} ({record.steps} filter steps)"
    )


def episode_entries(
    outcomes: Sequence[Any], records: Sequence[EpisodeRecord] = ()
) -> list[dict[str, Any]]:
    """summary.json's ``episodes``: one entry per episode of the bag's ``task_status``
    (``outcomes``, :class:`we_bringup.summary.EpisodeOutcome`), with
    ``outcome`` (``success``, the failure reason, or ``running`` for one the run stopped in),
    ``duration_s`` (simulated) and the live run's Eq. 7 and Eq. 8 of it (``records``, the
    :class:`EpisodeRecord` of each ended episode; None where the run has no
    record). An ended episode whose last statuses the bag missed still gets its record's entry."""
    by_episode = {int(r.episode): r for r in records}
    entries = []
    for outcome in outcomes:
        record = by_episode.pop(outcome.episode, None)
        if record is not None:
            entries.append({**record.to_dict(), "task_status": asdict(outcome)})
            continue
        state = {"succeeded": "success", "failed": outcome.failure_reason or "failure"}
        entries.append(
            {
                "episode": outcome.episode,
                "outcome": state.get(outcome.state, "running"),
                "duration_s": outcome.elapsed_s,
                "cosine_distance_eq7": None,
                "action_acceptance_eq8": None,
                "task_status": asdict(outcome),
            }
        )
    entries.extend(r.to_dict() for r in by_episode.values())
    return sorted(entries, key=lambda e: e["episode"])
