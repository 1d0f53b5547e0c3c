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

A step is one filter step: a human twist and the filtered twist that answers it, paired at the
episode's end by :func:`we_bringup.pairing.pair_twists` over the episode's twists as received
(:class:`StepLog`), the rule the bag summary pairs with, so both count the same unanswered human
twists. ``u_H`` is that human twist with the operator's gripper command of the same step,
``u_con`` the filtered twist with the filter's last gripper command when it arrived (7-D, the
action of the paper and of the offline evaluation). A filtered twist that answers no human twist
(a repeat, a dead-man zero) is no step. Eq. 7 and Eq. 8 of an episode come from
:mod:`we_common.action_metrics`, the functions the offline evaluation scores its episodes with.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from we_common.action_metrics import action_acceptance, mean_cosine_distance

from we_bringup.errors import BringupError
from we_bringup.pairing import MAX_LATENCY_NS, pair_twists

__all__ = [
    "TRANSITIONS",
    "EpisodeRecord",
    "EpisodeState",
    "EpisodeTracker",
    "StepLog",
    "episode_entries",
    "format_progress",
]

FloatArray = npt.NDArray[np.float64]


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


class StepLog:
    """The human and filtered twists of one episode as a subscriber received them; :meth:`steps`
    pairs them (:func:`we_bringup.pairing.pair_twists`, the bag summary's rule).

    Stamps and receive times are ns on one clock (the nodes' clock: the system's, or
    sim_robot's ``/clock``). A human gripper command belongs to the latest human twist (the
    operator publishes it right after the twist); a filtered twist takes the filter's gripper
    command last received.
    """

    def __init__(self) -> None:
        self._human: list[tuple[int, int]] = []  # (stamp, received)
        self._u_h: list[FloatArray] = []
        self._filtered: list[tuple[int, int]] = []
        self._u_con: list[FloatArray] = []
        self._human_gripper = 0.0
        self._filtered_gripper = 0.0

    def on_human_twist(self, twist: Sequence[float], stamp_ns: int, received_ns: int) -> None:
        self._human.append((int(stamp_ns), int(received_ns)))
        self._u_h.append(np.append(np.asarray(twist, dtype=np.float64), self._human_gripper))

    def on_human_gripper(self, value: float) -> None:
        self._human_gripper = float(value)
        if self._u_h:  # the gripper command of the latest human step
            self._u_h[-1][6] = self._human_gripper

    def on_filtered_gripper(self, value: float) -> None:
        self._filtered_gripper = float(value)

    def on_filtered_twist(self, twist: Sequence[float], stamp_ns: int, received_ns: int) -> None:
        self._filtered.append((int(stamp_ns), int(received_ns)))
        self._u_con.append(np.append(np.asarray(twist, dtype=np.float64), self._filtered_gripper))

    def steps(self, max_latency_ns: int = MAX_LATENCY_NS) -> tuple[FloatArray, FloatArray, int]:
        """``(u_H, u_con)`` (n, 7) of the n steps in stamp order, and the unanswered count."""
        pairing = pair_twists(self._human, self._filtered, max_latency_ns)
        u_h = np.array([self._u_h[i] for i, _ in pairing.pairs]).reshape(-1, 7)
        u_con = np.array([self._u_con[j] for _, j in pairing.pairs]).reshape(-1, 7)
        return u_h, u_con, pairing.unanswered


class EpisodeTracker:
    """The watch over the episodes (see the module docstring); ROS-free, fed plain data.

    The twists go to :attr:`step_log` while an episode runs; ``max_latency_ns`` bounds a
    step's latency (the filter's ``human_timeout_s``)."""

    def __init__(self, max_latency_ns: int = MAX_LATENCY_NS) -> None:
        self.state = EpisodeState.WAITING
        self.records: list[EpisodeRecord] = []
        self._episode: int | None = None  # sim_robot's episode number of the current one
        self._seed = 0
        self._started_wall_s = 0.0
        self._max_latency_ns = int(max_latency_ns)
        self._log = StepLog()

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
            u_h, u_con, unanswered = self._log.steps(self._max_latency_ns)
            record = EpisodeRecord(
                index=len(self.records),
                episode=episode,
                seed=self._seed,
                outcome=_outcome(status),
                duration_s=float(status.get("elapsed", math.nan)),
                wall_s=wall_s - self._started_wall_s,
                steps=len(u_h),
                unanswered=unanswered,
                cosine_distance_eq7=_metric(mean_cosine_distance, u_h, u_con),
                action_acceptance_eq8=_metric(action_acceptance, u_h, u_con),
            )
            self.records.append(record)
            return record
        fresh = self._episode is None or episode > self._episode
        if not done and fresh:
            self._go("running")
            self._episode, self._seed = episode, int(status.get("seed", 0))
            self._started_wall_s = wall_s
            self._log = StepLog()
        return None

    @property
    def step_log(self) -> StepLog | None:
        """The running episode's twists, to add to; None while no episode runs (a twist then
        belongs to no episode)."""
        return self._log if self.state is EpisodeState.RUNNING else None

    @property
    def current_episode(self) -> int | None:
        """sim_robot's number of the episode running or last ended."""
        return self._episode


def _metric(function, u_h: FloatArray, u_con: FloatArray) -> float:
    if not len(u_h):
        return math.nan
    return function(u_h, u_con, error=BringupError)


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
