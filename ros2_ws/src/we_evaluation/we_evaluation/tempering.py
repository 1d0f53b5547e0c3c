"""Burst tempering: how much of the operator's over-fast bursts the filter kept off the arm.

The simulated operator has over-fast bursts (:class:`~sim_operator.profiles.OperatorProfile`
``overspeed_*``: for ``overspeed_duration`` s its gains and speed limits are multiplied by
``overspeed_factor``). Over the steps ``k ∈ B`` of an episode at which a burst is on, with the
linear parts ``v_H,k`` of the operator's action ``u_H`` and ``v_con,k`` of the command ``u_con``
(m/s, base frame) and the operator's normal speed limit ``v̄`` (its profile's ``max_speed``)::

    x_H,k   = max(0, ‖v_H,k‖ − v̄)                 the operator's excess speed (m/s)
    x_con,k = min(x_H,k, max(0, ‖v_con,k‖ − v̄))   the part of it the command still carries
    burst tempering = 1 − Σ_B x_con,k / Σ_B x_H,k  (dimensionless, in [0, 1])

1: the command never exceeded the normal limit while the operator did (the whole excess removed);
0: the command carried all of it. A command faster than the operator's own (the planner's speed,
where the filter took ``u_R``) counts as removing nothing at that step, never less. Steps of a
burst at which the operator is not over-fast (near a goal, holding still, backing out) have no
excess and weigh nothing. ``None`` when the episode has no such step (no burst, or a burst that
never exceeded ``v̄``). The linear part alone: the angular limits are boosted alike, but m/s and
rad/s do not add.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from we_evaluation.errors import EvaluationError

__all__ = ["burst_tempering"]


def burst_tempering(
    u_h: npt.ArrayLike, u_con: npt.ArrayLike, bursting: npt.ArrayLike, normal_speed: float
) -> float | None:
    """The share of the operator's over-fast burst speed removed from the command (see the module
    docstring), from ``(T, >=3)`` actions (the first three columns: linear velocity, m/s), the
    ``(T,)`` burst flags and the operator's normal linear speed limit ``v̄`` (m/s).

    Raises:
        EvaluationError: mismatched shapes, non-finite values or a bad ``normal_speed``.
    """
    h = np.asarray(u_h, dtype=np.float64)
    c = np.asarray(u_con, dtype=np.float64)
    flags = np.asarray(bursting, dtype=bool)
    if h.ndim != 2 or h.shape[1] < 3 or c.shape != h.shape or flags.shape != (len(h),):
        raise EvaluationError(
            f"burst tempering needs u_h and u_con of one shape (T, >=3) and (T,) burst flags, "
            f"got {h.shape}, {c.shape} and {flags.shape}"
        )
    if not (math.isfinite(normal_speed) and normal_speed > 0.0):
        raise EvaluationError(f"normal_speed={normal_speed!r} m/s must be a finite number > 0")
    h, c = h[flags, :3], c[flags, :3]
    if not (np.isfinite(h).all() and np.isfinite(c).all()):
        raise EvaluationError("burst tempering needs finite u_h and u_con over the burst steps")
    excess_h = np.maximum(0.0, np.linalg.norm(h, axis=1) - normal_speed)
    excess_con = np.minimum(excess_h, np.maximum(0.0, np.linalg.norm(c, axis=1) - normal_speed))
    total = float(excess_h.sum())
    if total == 0.0:
        return None
    return 1.0 - float(excess_con.sum()) / total
