"""What a filter session step hands back: the commands to publish, the filter's internals, logs.

Plain data, no ROS: :class:`SessionOutput` carries the filtered twist (``[vx, vy, vz, wx, wy,
wz]``, m/s and rad/s, in the input's frame) and gripper opening velocity ``g`` (m/s) to publish,
the step's :class:`FilterDebug` and the :class:`LogEvent` values for the node to log, already
throttled by :class:`Throttle`; in mode ``we_numeric`` also the step's :class:`SolverFlags`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from we_filter.stamped import NS_PER_S, StampedScalar, StampedTwist

__all__ = [
    "DEBUG_ROWS",
    "THROTTLE_NS",
    "FilterDebug",
    "LogEvent",
    "SessionOutput",
    "SolverFlags",
    "StepRecord",
    "Throttle",
    "merge",
]

FloatArray = npt.NDArray[np.float64]
DEBUG_ROWS = ("e_R", "e_c", "W_c", "accepted")
THROTTLE_NS = NS_PER_S  # one log event per kind per second


@dataclass(frozen=True, slots=True)
class LogEvent:
    """Something for the node to log: ``level`` is ``"warn"`` or ``"error"``; already throttled."""

    level: str
    key: str
    message: str


@dataclass(frozen=True, slots=True)
class StepRecord:
    """A per-DOF record of one filter step of a channel: its ``stamp_ns``, the ``channel`` and
    its DOF ``labels``; each subclass adds its per-DOF arrays, each ``(len(labels),)``."""

    stamp_ns: int
    channel: str
    labels: tuple[str, ...]

    @classmethod
    def _joined(cls, channel: str, steps: tuple[Any, ...], rows: tuple[str, ...]) -> Any:
        """The steps of several channels as one record of ``cls``: the first one's stamp, the
        labels and each of ``rows`` concatenated in order."""
        labels = tuple(label for step in steps for label in step.labels)
        joined = {name: np.concatenate([getattr(step, name) for step in steps]) for name in rows}
        return cls(steps[0].stamp_ns, channel, labels, **joined)


@dataclass(frozen=True, slots=True)
class FilterDebug(StepRecord):
    """One filter step's internals, per DOF of its channel (``labels``).

    ``e_r`` (coefficient of restitution e_R, Eq. 2), ``e_c`` (Eq. 2 with the command c),
    ``effort`` (the work-energy W_c of Eq. 3, J for m/s) and ``accepted`` are each shaped
    ``(len(labels),)``, and so are the step's ``u_h``, ``u_r`` and ``u_con`` (the filter's
    output, before the clamp and the limiter) when the session records them. ``accepted`` is
    the per-DOF Eq. 5 flag (``|e_R| < e_b``: the human's component admitted unchanged; a
    baseline sets it by its own rule), the flags the diagnostics' per-DOF acceptance counts;
    it is not the paper's Eq. 8, a per-step test of the whole action (``u_H·u_con > 0``,
    :mod:`we_filter.diagnostics`).
    """

    e_r: npt.NDArray[np.float64]
    e_c: npt.NDArray[np.float64]
    effort: npt.NDArray[np.float64]
    accepted: npt.NDArray[np.bool_]
    u_h: npt.NDArray[np.float64] | None = None
    u_r: npt.NDArray[np.float64] | None = None
    u_con: npt.NDArray[np.float64] | None = None

    @classmethod
    def join(cls, channel: str, debugs: tuple[FilterDebug, ...]) -> FilterDebug:
        """The steps of several channels as one, their DOFs in order (the first one's stamp)."""
        rows = ("e_r", "e_c", "effort", "accepted")
        if all(d.u_h is not None and d.u_r is not None and d.u_con is not None for d in debugs):
            rows += ("u_h", "u_r", "u_con")
        return cls._joined(channel, debugs, rows)

    def quantities(self) -> dict[str, npt.NDArray[np.float64]]:
        """Each quantity per DOF by its debug-topic name: ``u_h``, ``u_r`` (the inputs),
        ``u_con`` (the filter's output, before the clamp and the limiter), ``e_r``, ``e_c``,
        ``w_c`` and ``accepted`` (1.0 or 0.0); the inputs and output only when recorded."""
        named = {"u_h": self.u_h, "u_r": self.u_r, "u_con": self.u_con}
        out = {k: np.asarray(v, dtype=np.float64) for k, v in named.items() if v is not None}
        out.update(e_r=self.e_r, e_c=self.e_c, w_c=self.effort)
        out["accepted"] = self.accepted.astype(np.float64)
        return out

    def layout(self) -> tuple[tuple[str, int, int], ...]:
        """std_msgs/MultiArrayLayout dimensions ``(label, size, stride)``, row-major.

        Dimension 0 is the quantity, labelled ``"e_R,e_c,W_c,accepted"`` (4 rows); dimension 1
        the DOF, labelled with the channel's DOF names (``"vx,vy,vz,wx,wy,wz"``, ``"g"``, or
        the seven of an ``"action"`` step). Element ``[i, j]`` is ``data[i * n + j]`` with
        ``n = len(labels)``; row ``accepted`` is the per-DOF Eq. 5 flag, 1.0 or 0.0 (the label
        keeps its name ``accepted``: recorded bags and their readers match it).
        """
        n, rows = len(self.labels), len(DEBUG_ROWS)
        return ((",".join(DEBUG_ROWS), rows, rows * n), (",".join(self.labels), n, n))

    def data(self) -> list[float]:
        """The flat row-major data of :meth:`layout`."""
        rows = (self.e_r, self.e_c, self.effort, self.accepted.astype(np.float64))
        return np.concatenate(rows).tolist()


@dataclass(frozen=True, slots=True)
class SolverFlags(StepRecord):
    """The numeric solver's outcome of one filter step (mode ``we_numeric``), per DOF of its
    channel (``labels``): the :class:`~we_filter.numeric.NumericResult` fields ``solved`` (Eq. 5
    rejected the DOF, Eq. 6 was solved by SLSQP), ``converged``, ``returned_x0`` (the command is
    ``x0 = u_R``), ``violated`` (the command breaks ``|e_c| <= e_b``), bools, and ``status``
    (SLSQP's exit mode, :data:`~we_filter.numeric.NOT_SOLVED` where no solve ran), each shaped
    ``(len(labels),)``. Not published by the node (its ``filter_debug`` layout is every mode's).
    """

    solved: npt.NDArray[np.bool_]
    converged: npt.NDArray[np.bool_]
    returned_x0: npt.NDArray[np.bool_]
    violated: npt.NDArray[np.bool_]
    status: npt.NDArray[np.int64]

    @classmethod
    def join(cls, channel: str, flags: tuple[SolverFlags, ...]) -> SolverFlags:
        """The steps of several channels as one, their DOFs in order (the first one's stamp)."""
        rows = ("solved", "converged", "returned_x0", "violated", "status")
        return cls._joined(channel, flags, rows)


@dataclass(frozen=True, slots=True)
class SessionOutput:
    """What to publish after one input or tick; ``None`` means publish nothing on that topic.

    ``solver`` (mode ``we_numeric``, beside ``debug``) is the numeric solver's outcome of the
    filter step, per DOF; None in the other modes and without a filter step.
    """

    twist: StampedTwist | None = None
    gripper: StampedScalar | None = None
    debug: FilterDebug | None = None
    events: tuple[LogEvent, ...] = ()
    solver: SolverFlags | None = None

    @property
    def action(self) -> FloatArray | None:
        """The whole command ``u_con = [vx, vy, vz, wx, wy, wz, g]`` (shape ``(7,)``; m/s, rad/s,
        m/s) when both a twist and a gripper command are published, else None."""
        if self.twist is None or self.gripper is None:
            return None
        return np.append(self.twist.twist, self.gripper.value)


NOTHING = SessionOutput()


def merge(*outputs: SessionOutput, events: tuple[LogEvent, ...] = ()) -> SessionOutput:
    """One output from several taken in order: the last twist and the last gripper command (the
    ones the arm ends up with), the debug of every filter step (joined as channel ``"action"``
    when there are several, and so the solver flags) and ``events`` followed by the outputs'
    events."""
    twist = next((o.twist for o in reversed(outputs) if o.twist is not None), None)
    gripper = next((o.gripper for o in reversed(outputs) if o.gripper is not None), None)
    debugs = tuple(o.debug for o in outputs if o.debug is not None)
    debug = FilterDebug.join("action", debugs) if len(debugs) > 1 else next(iter(debugs), None)
    flags = tuple(o.solver for o in outputs if o.solver is not None)
    solver = SolverFlags.join("action", flags) if len(flags) > 1 else next(iter(flags), None)
    events = events + tuple(e for o in outputs for e in o.events)
    return SessionOutput(twist=twist, gripper=gripper, debug=debug, events=events, solver=solver)


class Throttle:
    """At most one event per key per :data:`THROTTLE_NS` of session time."""

    def __init__(self) -> None:
        self._last: dict[str, int] = {}

    def event(self, now_ns: int, level: str, key: str, message: str) -> tuple[LogEvent, ...]:
        """The event, or nothing when one with the same key went out less than a second ago."""
        last = self._last.get(key)
        if last is not None and 0 <= now_ns - last < THROTTLE_NS:
            return ()
        self._last[key] = now_ns
        return (LogEvent(level, key, message),)
