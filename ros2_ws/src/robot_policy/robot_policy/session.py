"""ROS-free logic of the ``robot_policy`` node: input checks, staleness, when to publish what.

The node hands over each ``ee_pose`` and ``gripper_opening`` as plain data with its receive time
(ns, node clock) and asks for an action at its fixed rate:

- before both a pose and an opening have arrived: nothing is published (``None``);
- when either is older than ``state_timeout`` (receive time): a zero action, flagged ``stale``;
- otherwise the planner's action, computed at the node's time.

A pose in another frame than ``panda_link0`` (``we_common.interfaces.BASE_FRAME``) or with
non-finite values, and a non-finite or negative opening, are refused (the previous good one stays,
and ages).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from we_common.checks import Verdict, instance_of
from we_common.interfaces import BASE_FRAME

from robot_policy.errors import PolicyError
from robot_policy.planner import Phase, Planner, PlannerOutput

__all__ = ["PolicySession", "PolicySessionConfig", "PolicyTick", "Verdict"]


@dataclass(frozen=True)
class PolicySessionConfig:
    """``state_timeout`` (s): pose or opening older than this makes the output zero."""

    state_timeout: float = 0.5

    def __post_init__(self) -> None:
        if not (math.isfinite(self.state_timeout) and self.state_timeout > 0.0):
            raise PolicyError(f"state_timeout must be finite and > 0 s, got {self.state_timeout!r}")


@dataclass(frozen=True)
class PolicyTick:
    """The action to publish (7,) and why: ``stale`` means a zero for lack of fresh state."""

    action: npt.NDArray[np.float64]
    phase: Phase
    stale: bool
    output: PlannerOutput | None


class PolicySession:
    """Feeds the planner with the latest good state and decides what the node publishes."""

    def __init__(self, planner: Planner, config: PolicySessionConfig | None = None) -> None:
        self._planner = planner
        self._config = instance_of(
            "config", config, PolicySessionConfig, PolicyError, PolicySessionConfig
        )
        self._position: npt.NDArray[np.float64] | None = None
        self._orientation: npt.NDArray[np.float64] | None = None
        self._opening: float | None = None
        self._pose_ns = 0
        self._opening_ns = 0

    @property
    def planner(self) -> Planner:
        """The planner fed by this session."""
        return self._planner

    def on_pose(
        self, frame_id: str, position: npt.ArrayLike, orientation: npt.ArrayLike, now_ns: int
    ) -> Verdict:
        """An ``ee_pose`` received at ``now_ns``: tool position (m) and quaternion x, y, z, w."""
        if frame_id != BASE_FRAME:
            return Verdict(False, f"ee_pose frame_id {frame_id!r} is not {BASE_FRAME!r}")
        try:
            p = np.asarray(position, dtype=float).reshape(3)
            q = np.asarray(orientation, dtype=float).reshape(4)
        except (TypeError, ValueError) as err:
            return Verdict(False, f"ee_pose is not a position and a quaternion: {err}")
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
            return Verdict(False, f"ee_pose has a non-finite value: {p.tolist()}, {q.tolist()}")
        norm = float(np.linalg.norm(q))
        if abs(norm - 1.0) > 0.01:
            return Verdict(False, f"ee_pose orientation is not a unit quaternion (norm {norm:.4g})")
        self._position, self._orientation, self._pose_ns = p, q / norm, int(now_ns)
        return Verdict(True)

    def on_opening(self, opening: float, now_ns: int) -> Verdict:
        """A ``gripper_opening`` (m between the fingers) received at ``now_ns``."""
        try:
            w = float(opening)
        except (TypeError, ValueError):
            return Verdict(False, f"gripper_opening {opening!r} is not a number")
        if not math.isfinite(w) or w < -1e-3:
            return Verdict(False, f"gripper_opening {w!r} m is not a finite opening")
        self._opening, self._opening_ns = max(w, 0.0), int(now_ns)
        return Verdict(True)

    def tick(self, now_ns: int) -> PolicyTick | None:
        """The action to publish at ``now_ns``, or ``None`` before the first full state."""
        if self._position is None or self._orientation is None or self._opening is None:
            return None
        timeout_ns = self._config.state_timeout * 1e9
        if now_ns - self._pose_ns > timeout_ns or now_ns - self._opening_ns > timeout_ns:
            return PolicyTick(np.zeros(7), self._planner.phase, True, None)
        output = self._planner.step(now_ns * 1e-9, self._position, self._orientation, self._opening)
        return PolicyTick(output.action, output.phase, False, output)

    def reset(self, seed: int | None = None) -> None:
        """Restart the task (new goal noise from ``seed``); the latest state is kept."""
        self._planner.reset(seed)
