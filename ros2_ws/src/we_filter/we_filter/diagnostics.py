"""The filter's 1 Hz diagnostics: counters, the two acceptance metrics, and the status they give.

Counters (:data:`COUNTERS`) are totals since the session started. Both acceptance metrics are
taken over the same window, the last ``diagnostics_window`` filter steps of the channel carrying
the twist (``"twist"``, or ``"action"`` with ``whole_action``); the gripper's per-DOF one over the
last ``diagnostics_window`` steps of the channel carrying the gripper:

* **Action acceptance (Eq. 8)**, ``action_acceptance_eq8``: the paper's acceptance ratio, the
  share of steps whose human action ``u_H`` and filter output ``u_con`` point the same way over
  the whole action, ``u_H·u_con > 0`` (:class:`ActionWindow` says which vectors a step has in
  each arrangement). A step with ``u_H = 0`` (operator idle) has ``u_H·u_con = 0``: it counts, as
  rejected, as in the paper. ``twist_acceptance_eq8`` is the same test on the six twist DOFs
  alone (``u_H,twist·u_con,twist > 0``): in the split arrangement the two filters decide apart, and
  a twist step that the twist filter stopped (``u_con,twist = 0``) counts as accepted by the whole
  action's product whenever the gripper moves the operator's way.
* **Per-DOF acceptance (Eq. 5)**, ``per_dof_acceptance_eq5`` (the six twist DOFs together),
  ``per_dof_acceptance_eq5_<dof>`` (each of them) and ``gripper_per_dof_acceptance_eq5``: the share
  of DOF-steps the filter flagged ``accepted``, its human component admitted unchanged. For ``we``
  and ``we_numeric`` that is Eq. 5, ``|e_R| < e_b``; a baseline flags by its own rule
  (:mod:`we_filter.baselines`). Every step counts, idle ones included.

The two differ where the filter changes the action without reversing it, and on idle steps. The
WE-Filter's replacement (Eq. 6) keeps the human's sign and bounds its magnitude (``0 <= c*h <= h^2``
per DOF), so a step with DOFs rejected by Eq. 5 still has ``u_H·u_con > 0`` when any DOF kept a
non-zero share of the human's action; MDA's zero fallback (``u_con = 0``) is rejected by both; an
idle step is rejected by Eq. 8 whatever its flags say (``passthrough`` flags it accepted). A
direction baseline deciding over the whole vector (``mda``, ``ocip_robot``, ``mig``; the paper's
MDA) accepts all DOFs of a step (``u_con = u_H != 0``) or none (``u_con = 0``, or ``u_R`` against
``u_H``): on one filter's steps (the whole action, or ``twist_acceptance_eq8`` in
the split arrangement) the two then agree. Neither metric decides a status level: the levels come
from the counters and the channels' dead-man and robot-input state only.

Numeric solver (mode ``we_numeric`` only): ``numeric_solved``, ``numeric_converged``,
``numeric_returned_x0`` and ``numeric_violated`` (:data:`NUMERIC_KEYS`) are the
:class:`~we_filter.numeric.NumericStats` of the session's filters summed over its channels, totals
since the session started (:meth:`~we_filter.session.FilterSession.solver_stats`): rejected
DOF-steps solved by SLSQP, those it reported converged, those whose command is the initial value
``x0 = u_R``, those whose command breaks ``|e_c| <= e_b``. The other modes report no such key.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from we_filter.channel import GRIPPER, TWIST, TWIST_LABELS, Channel
from we_filter.numeric import NumericStats
from we_filter.output_state import State

__all__ = [
    "COUNTERS",
    "HOLDING",
    "holding",
    "NUMERIC_KEYS",
    "ActionWindow",
    "DiagnosticsReport",
    "diagnostics_report",
    "numeric_counts",
    "status_name",
]

FloatArray = npt.NDArray[np.float64]

COUNTERS = (
    "twist_steps",
    "gripper_steps",
    "dropped_nonfinite",
    "dropped_out_of_order",
    "dropped_future_stamp",
    "stale_human",
    "stale_robot",
    "deadman_stops",
    "presence_stops",
    "anticipated_stops",
    "frame_refused",
    "clamped",
    "rate_limited",
    "filter_errors",
    "clock_jumps",
    "debug_saturated",
)

#: The diagnostics keys of the numeric solver's counters (mode ``we_numeric``), each the
#: :class:`~we_filter.numeric.NumericStats` field of the same name without ``numeric_``.
NUMERIC_KEYS = ("numeric_solved", "numeric_converged", "numeric_returned_x0", "numeric_violated")


HOLDING = frozenset({State.IDLE, State.STOPPED, State.PAUSED})
"""The output states in which a channel holds: nothing commanded, or a stop completed."""


def holding(channel: Channel) -> bool:
    """Whether ``channel`` holds (its output state is one of :data:`HOLDING`)."""
    return channel.state.state in HOLDING


def numeric_counts(stats: NumericStats) -> dict[str, int]:
    """The numeric solver's counts ``stats`` under their :data:`NUMERIC_KEYS`."""
    return {key: int(getattr(stats, key.removeprefix("numeric_"))) for key in NUMERIC_KEYS}


class ActionWindow:
    """``u_H·u_con`` of the last filter steps of the channel carrying the twist: Eq. 8's window.

    ``u_con`` is the filter's output (Eq. 6), before the session's velocity clamp and output
    limiter: those are the node's safety layers, not the paper's filter, and Eq. 5's flags are
    the filter's too.

    *Whole action* (one 7-DOF channel): a step is a filter step and ``u_H·u_con`` runs over
    ``[vx, vy, vz, wx, wy, wz, g]``, the paper's Eq. 8 exactly.

    *Split* (a twist and a gripper channel, each stepping on its own input at its own time): a step
    is a twist step completed with the gripper's latest values,
    ``u_H·u_con = u_H,twist·u_con,twist + g_H*g_con`` where ``(g_H, g_con)`` is the gripper's latest
    filter step at or before the twist step's instant (a gripper step at the same ``now_ns``
    counts, so that :meth:`~we_filter.session.FilterSession.on_action` pairs a twist with its own
    action's gripper), and ``g_H*g_con = 0`` when the gripper has not stepped since the start or
    the last reset, or holds (its dead-man committed: no gripper action). Why: the paper's step is
    one whole action and its product runs over all seven DOFs. The twist carries six of them and
    is the channel whose steps the per-DOF metric counts; leaving the gripper out would count a
    step in which the operator only opens or closes the gripper (twist zero) as rejected, where
    the paper's product accepts it when the filter lets the gripper move the operator's way.

    The session calls :meth:`record` at every filter step, right after it puts the step's flags
    into the channel's window; :meth:`acceptance` takes the entries of the steps that window
    holds, so a reset (it empties the windows) and a new ``diagnostics_window`` apply to both.
    """

    def __init__(self, twist: Channel, gripper: Channel) -> None:
        self._twist = twist
        self._gripper = gripper
        # Per twist step: [u_H·u_con of the twist, g_H*g_con].
        self._steps: deque[list[float]] = deque(maxlen=twist.window.maxlen)
        self._gripper_product: float | None = None  # the gripper's latest filter step
        self._twist_ns: int | None = None  # the instant of the latest twist step

    def record(self, channel: Channel, u_h: FloatArray, u_con: FloatArray, now_ns: int) -> None:
        """One filter step of ``channel`` at ``now_ns``: the human action ``u_h`` and the filter's
        output ``u_con`` (both ``(channel.dof,)``)."""
        if channel is self._twist:
            if self._steps.maxlen != channel.window.maxlen:
                self._steps = deque(self._steps, maxlen=channel.window.maxlen)
            twist = slice(0, TWIST.dof)  # the twist part comes first in a channel carrying both
            product = float(np.dot(u_h[twist], u_con[twist]))
            if channel is self._gripper:
                gripper = float(np.dot(u_h[TWIST.dof :], u_con[TWIST.dof :]))
            elif self._gripper_active():
                assert self._gripper_product is not None
                gripper = self._gripper_product
            else:
                gripper = 0.0
            self._steps.append([product, gripper])
            self._twist_ns = now_ns
        elif channel is self._gripper:
            product = float(np.dot(u_h, u_con))
            self._gripper_product = product
            if self._steps and now_ns == self._twist_ns:
                self._steps[-1][1] = product

    def acceptance(self) -> float:
        """Eq. 8 over the window: the share of its steps with ``u_H·u_con > 0`` over the whole
        action (NaN if none)."""
        return self._share(lambda twist, gripper: twist + gripper > 0.0)

    def twist_acceptance(self) -> float:
        """Eq. 8 on the twist part alone: the share with ``u_H,twist·u_con,twist > 0``."""
        return self._share(lambda twist, _gripper: twist > 0.0)

    def _share(self, accepted: Callable[[float, float], bool]) -> float:
        n = min(len(self._twist.window), len(self._steps))
        if n == 0:
            return math.nan
        steps = list(self._steps)[len(self._steps) - n :]
        return sum(accepted(twist, gripper) for twist, gripper in steps) / n

    def _gripper_active(self) -> bool:
        """The gripper's latest step counts: one since the last reset, and no dead-man hold."""
        return (
            self._gripper_product is not None
            and len(self._gripper.window) > 0
            and not holding(self._gripper)
        )


@dataclass(frozen=True, slots=True)
class DiagnosticsReport:
    """The 1 Hz diagnostics: ``level`` 0 OK, 1 WARN, 2 ERROR (diagnostic_msgs/DiagnosticStatus).

    The acceptance metrics (module docstring; NaN before the first step):
    ``action_acceptance_eq8`` (Eq. 8, whole action), ``twist_acceptance_eq8`` (Eq. 8, twist part),
    ``per_dof_acceptance_eq5`` (Eq. 5 flags over the six twist DOFs),
    ``per_dof_acceptance_eq5_by_dof`` (per twist DOF, in :data:`TWIST_LABELS` order; published as
    ``per_dof_acceptance_eq5_<dof>``) and ``gripper_per_dof_acceptance_eq5``; ``window_steps``
    is the number of twist steps they are taken over. ``counters`` are totals since start,
    ``new_counts`` since the previous report. ``solver`` is the numeric solver's counts since
    start, summed over the channels (published as :data:`NUMERIC_KEYS`), None unless the mode
    is ``we_numeric``.
    """

    stamp_ns: int
    level: int
    message: str
    mode: str
    frame_id: str
    action_acceptance_eq8: float
    twist_acceptance_eq8: float
    per_dof_acceptance_eq5: float
    per_dof_acceptance_eq5_by_dof: tuple[float, ...]
    gripper_per_dof_acceptance_eq5: float
    window_steps: int
    holding_twist: bool
    holding_gripper: bool
    counters: dict[str, int]
    new_counts: dict[str, int]
    solver: NumericStats | None = None
    state_twist: str = State.IDLE.name
    state_gripper: str = State.IDLE.name
    operator_present: bool | None = None

    def key_values(self) -> list[tuple[str, str]]:
        """Flat ``(key, value)`` strings for diagnostic_msgs/KeyValue."""
        pairs = [
            ("mode", self.mode),
            ("frame_id", self.frame_id),
            ("action_acceptance_eq8", f"{self.action_acceptance_eq8:.6g}"),
            ("twist_acceptance_eq8", f"{self.twist_acceptance_eq8:.6g}"),
            ("per_dof_acceptance_eq5", f"{self.per_dof_acceptance_eq5:.6g}"),
            ("gripper_per_dof_acceptance_eq5", f"{self.gripper_per_dof_acceptance_eq5:.6g}"),
            ("window_steps", str(self.window_steps)),
            ("holding_twist", str(self.holding_twist).lower()),
            ("holding_gripper", str(self.holding_gripper).lower()),
            ("output_state_twist", self.state_twist),
            ("output_state_gripper", self.state_gripper),
            ("paused", str(self.state_twist in _PAUSED).lower()),
            ("operator_present", _tristate(self.operator_present)),
        ]
        pairs += [
            (f"per_dof_acceptance_eq5_{label}", f"{ratio:.6g}")
            for label, ratio in zip(TWIST_LABELS, self.per_dof_acceptance_eq5_by_dof, strict=True)
        ]
        pairs += [(name, str(count)) for name, count in self.counters.items()]
        if self.solver is not None:
            pairs += [(key, str(count)) for key, count in numeric_counts(self.solver).items()]
        return pairs


_PAUSED = (State.PAUSING.name, State.PAUSED.name)


def _tristate(value: bool | None) -> str:
    return "unknown" if value is None else str(value).lower()


def status_name(node_name: str) -> str:
    """The DiagnosticStatus name of the node's filter: ``"<node name>: filter"``."""
    return f"{node_name}: filter"


def diagnostics_report(
    now_ns: int,
    *,
    mode: str,
    frame_id: str,
    twist: Channel,
    gripper: Channel,
    counters: dict[str, int],
    new_counts: dict[str, int],
    action: ActionWindow | None = None,
    solver: NumericStats | None = None,
    robot_timeout_ns: int | None = None,
    operator_present: bool | None = None,
) -> DiagnosticsReport:
    """The report of the channels carrying the twist and the gripper (one channel carries both
    over the whole action) and of their Eq. 8 window ``action`` (None: no window kept, Eq. 8
    reported NaN); ``new_counts`` are the counts since the previous report, ``solver`` the
    numeric solver's counts since start (None: not mode ``we_numeric``), ``robot_timeout_ns``
    the robot input's timeout (None: its staleness is not judged), ``operator_present`` the last
    ``hand_tracked`` (None: never told). The level (:func:`_status`) is OK while the filter runs,
    waits, holds after the dead-man or is paused; WARN only on inputs refused or stale since the
    last report, or a robot input stale while the operator commands; ERROR on frame refusals."""
    accepted = twist.acceptance(TWIST)
    if len(accepted):
        per_dof = tuple(float(x) for x in accepted.mean(axis=0))
        per_dof_all = float(accepted.mean())
    else:
        per_dof, per_dof_all = (math.nan,) * TWIST.dof, math.nan
    gripper_accepted = gripper.acceptance(GRIPPER)
    gripper_ratio = float(gripper_accepted.mean()) if len(gripper_accepted) else math.nan
    level, message = _status(twist, now_ns, new_counts, robot_timeout_ns, operator_present)
    return DiagnosticsReport(
        stamp_ns=now_ns,
        level=level,
        message=message,
        mode=mode,
        frame_id=frame_id,
        action_acceptance_eq8=math.nan if action is None else action.acceptance(),
        twist_acceptance_eq8=math.nan if action is None else action.twist_acceptance(),
        per_dof_acceptance_eq5=per_dof_all,
        per_dof_acceptance_eq5_by_dof=per_dof,
        gripper_per_dof_acceptance_eq5=gripper_ratio,
        window_steps=len(twist.window),
        holding_twist=holding(twist),
        holding_gripper=holding(gripper),
        counters=dict(counters),
        new_counts=new_counts,
        solver=solver,
        state_twist=twist.state.state.name,
        state_gripper=gripper.state.state.name,
        operator_present=operator_present,
    )


_WARN_COUNTS = (
    "dropped_nonfinite", "dropped_out_of_order", "dropped_future_stamp", "stale_human",
    "stale_robot", "filter_errors",
)  # fmt: skip
_MESSAGES = {
    State.IDLE: "waiting for human input",
    State.FOLLOWING: "filtering",
    State.STOPPING: "stopping ahead of the input deadline",
    State.RESTING: "stopped ahead of the input deadline",
    State.HALTING: "stopping: human input timed out or operator absent",
    State.STOPPED: "stopped: no human input (dead-man), holding",
    State.PAUSING: "pausing (~/pause)",
    State.PAUSED: "paused (~/pause)",
}


def _status(
    twist: Channel, now_ns: int, new_counts: dict[str, int], robot_timeout_ns: int | None,
    operator_present: bool | None,
) -> tuple[int, str]:  # fmt: skip
    """The status level and message of the channel carrying the twist."""
    if new_counts["frame_refused"]:
        return 2, "twist inputs refused: frame_id mismatch or empty"
    state = twist.state.state
    commanding = state in (State.FOLLOWING, State.STOPPING, State.RESTING)
    if (
        commanding
        and robot_timeout_ns is not None
        and (twist.robot_time is None or now_ns - twist.robot_time >= robot_timeout_ns)
    ):
        return 1, "robot input stale or missing: publishing zero"
    if any(new_counts[k] for k in _WARN_COUNTS):
        return 1, "inputs dropped (non-finite, out of order, stale) or filter errors"
    if operator_present is False and state in (State.HALTING, State.STOPPED, State.IDLE):
        return 0, "operator absent (hand_tracked false): stopped"
    return 0, _MESSAGES[state]
