"""The paper's baseline filters: OCIP / MDA (Eq. 1), mode insertion gradient (MIG), pass-through.

Every baseline has the WE-Filter's interface: ``dof``, ``step(u_h, u_r, *, grad=None)``,
``reset()``, and returns a :class:`~we_filter.core.FilterResult` shaped like ``u_h``, with
``accepted`` a bool array of shape ``(dof,)`` (or ``(B, dof)``). Input checks, batch handling and
the error behaviour (``WEFilterError``, state unchanged) are the WE-Filter's.

Diagnostics: a baseline decides by direction only, so it has no restitution or effort of its own.
``e_r``, ``e_c`` and ``effort`` of a baseline's result are the WE quantities (Eq. 2 and Eq. 3)
*of its output*, computed with the baseline's own previous-step state and the masses and tolerance
given to its constructor (the WE-Filter's defaults): the same axes as the WE-Filter's, so that
Fig. 5/6-style plots and tables compare like with like. They never influence the command.

Post-rejection plans, used when the human's action is rejected:
``"zero"`` applies a zero action (the paper's MDA baseline: the robot stops, the safe fallback);
``"robot"`` applies the robot's action (never-fail: the robot always moves on).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from we_filter.core import (
    DEFAULT_DOF,
    DEFAULT_M_H,
    DEFAULT_M_R,
    DEFAULT_TOLERANCE,
    FilterResult,
    _StatefulFilter,
)
from we_filter.errors import WEFilterError

__all__ = ["POST_REJECTIONS", "SCOPES", "MIGFilter", "OCIPFilter", "PassThrough"]

POST_REJECTIONS: tuple[str, ...] = ("zero", "robot")
SCOPES: tuple[str, ...] = ("vector", "component")

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


def _choice(name: str, value: object, allowed: tuple[str, ...]) -> str:
    if value not in allowed:
        raise WEFilterError(f"{name} must be one of {', '.join(allowed)}; got {value!r}")
    return str(value)


class _DirectionFilter(_StatefulFilter):
    """Accept-or-replace by the sign of a score; subclasses supply the score."""

    def __init__(
        self,
        dof: int = DEFAULT_DOF,
        post_rejection: str = "zero",
        scope: str = "vector",
        m_r: float = DEFAULT_M_R,
        m_h: float = DEFAULT_M_H,
        tolerance: float | ArrayLike = DEFAULT_TOLERANCE,
        weights: ArrayLike | None = None,
    ) -> None:
        super().__init__(dof, m_r=m_r, m_h=m_h, tolerance=tolerance)
        self.post_rejection: str = _choice("post_rejection", post_rejection, POST_REJECTIONS)
        self.scope: str = _choice("scope", scope, SCOPES)
        # Per-DOF weights of the score (a unit-scaled dot product); None: the plain sum.
        self.weights: FloatArray | None = None
        if weights is not None:
            w = np.asarray(weights, dtype=np.float64)
            if w.shape != (dof,) or not (np.isfinite(w).all() and (w > 0.0).all()):
                raise WEFilterError(f"weights must be {dof} finite numbers > 0, got {weights!r}")
            self.weights = w

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(dof={self.dof}, post_rejection={self.post_rejection!r}, "
            f"scope={self.scope!r})"
        )

    def _decide(
        self, h: FloatArray, r: FloatArray, score: FloatArray
    ) -> tuple[FloatArray, BoolArray]:
        """Accept where ``score > 0`` (per DOF or summed over the vector); else post-reject."""
        if self.weights is not None:
            score = score * self.weights
        if self.scope == "vector":
            accepted = np.broadcast_to(score.sum(axis=-1, keepdims=True) > 0.0, h.shape).copy()
        else:
            accepted = score > 0.0
        fallback = r if self.post_rejection == "robot" else 0.0
        return np.where(accepted, h, fallback), accepted


class OCIPFilter(_DirectionFilter):
    """Eq. 1 (OCIP): accept the human's action when it points the robot's way, ``u_H·u_R > 0``.

    Args:
        dof: number of degrees of freedom.
        post_rejection: ``"zero"`` (the paper's MDA baseline) or ``"robot"`` (never-fail).
        scope: ``"vector"`` applies Eq. 1 to the whole action vector (accept all DOF or none, as
            in the paper; mixes m/s and rad/s in the dot product); ``"component"`` applies it to
            each DOF separately (``h_i * r_i > 0``).
        m_r, m_h, tolerance: used only for the WE diagnostics of the output (module docstring).
        weights: per-DOF positive weights ``w`` of the score, ``sum_i w_i h_i r_i > 0`` (a
            unit-scaled dot product, e.g. ``w_i = 1 / s_i**2`` with ``s_i`` a DOF's speed
            scale); ``None``: the plain dot product.

    The inequality is strict: a zero human action (or one orthogonal to the robot's) is rejected.
    """

    def step(
        self, u_h: ArrayLike, u_r: ArrayLike, *, grad: ArrayLike | None = None
    ) -> FilterResult:
        """Filter one step; ``grad`` is accepted for a uniform interface and ignored."""
        h, r, den = self._inputs(u_h, u_r)
        c, accepted = self._decide(h, r, h * r)  # Eq. 1: u_H·u_R > 0
        return self._finish(h, r, c, accepted, den)


class MIGFilter(_DirectionFilter):
    """Mode insertion gradient criterion: accept the human's action when it decreases the task cost.

    For velocity control (``x' = u``) the mode insertion gradient of switching from the nominal
    zero action to the human's action for an infinitesimal time is ``dJ/dλ = ∇J · u_H``
    (Maxwell's-demon form of Tzorakoleftherakis & Murphey; Broad et al.). The human's action is
    accepted when it is a descent direction, ``∇J · u_H < 0`` (strictly), over the whole vector or
    per component (``scope``); otherwise the post-rejection plan applies (default ``"zero"``, the
    MDA choice; ``"robot"`` applies the planner's action).

    The cost gradient ``∇J`` at the current state is passed to :meth:`step` as ``grad`` (same
    shape as ``u_h``, in cost per unit of the action). Without it the planner's action is taken as
    the steepest-descent direction of its cost, ``∇J = -u_R``, the usual assumption for a planner
    that follows its cost gradient; the test then reads ``u_H·u_R > 0`` (Eq. 1).

    Args:
        dof, post_rejection, scope: as for :class:`OCIPFilter`.
        m_r, m_h, tolerance: used only for the WE diagnostics of the output.
    """

    def step(
        self, u_h: ArrayLike, u_r: ArrayLike, *, grad: ArrayLike | None = None
    ) -> FilterResult:
        """Filter one step with the task-cost gradient ``grad`` (default ``-u_r``)."""
        h, r, den = self._inputs(u_h, u_r)
        if grad is None:
            g = -r
        else:
            g = self._array("grad", grad)
            if g.shape != h.shape:
                raise WEFilterError(f"grad shape {g.shape} differs from u_h shape {h.shape}")
        c, accepted = self._decide(h, r, -(g * h))  # descent: ∇J·u_H < 0
        return self._finish(h, r, c, accepted, den)


class PassThrough(_StatefulFilter):
    """The human's action unchanged (``accepted`` all True), with the WE diagnostics of it."""

    def __init__(
        self,
        dof: int = DEFAULT_DOF,
        m_r: float = DEFAULT_M_R,
        m_h: float = DEFAULT_M_H,
        tolerance: float | ArrayLike = DEFAULT_TOLERANCE,
    ) -> None:
        super().__init__(dof, m_r=m_r, m_h=m_h, tolerance=tolerance)

    def __repr__(self) -> str:
        return f"PassThrough(dof={self.dof})"

    def step(
        self, u_h: ArrayLike, u_r: ArrayLike, *, grad: ArrayLike | None = None
    ) -> FilterResult:
        """Return ``u_h`` as the command; ``u_r`` is checked and used for ``e_r`` only."""
        h, r, den = self._inputs(u_h, u_r)
        return self._finish(h, r, h.copy(), np.ones(h.shape, dtype=bool), den)
