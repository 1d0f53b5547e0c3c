"""The paper's per-trial action metrics, Eq. 7 and Eq. 8, defined once (numpy, no I/O).

A trial is ``T`` steps of an action of ``dof`` components: ``u_H`` the human's action, ``u_con``
the command applied in its place. The evaluation (``we_evaluation.metrics``, offline) and the
live pipeline (``we_bringup``, per episode over ROS) both call these functions, so a live episode
and an offline one are scored by the same code.

* :func:`cosine_distance` (Eq. 7 per step) and :func:`mean_cosine_distance` (over a trial). Zero
  vectors, which Eq. 7 leaves undefined (0/0): ``D = 0`` when both are zero, ``D = 1``
  (orthogonal) when exactly one is.
* :func:`action_acceptance` (Eq. 8): the share of steps with ``u_H·u_con > 0`` over the whole
  action vector; a step with ``u_H = 0`` is not accepted.

A step without an operator (``u_H`` all NaN) is no step of the trial: both trial metrics leave it
out. Every function raises ``error`` (the caller's package exception type, ``ValueError`` by
default) with a message naming the offending input, as :mod:`we_common.checks` does.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

__all__ = [
    "action_acceptance",
    "action_matrix",
    "cosine_distance",
    "mean_cosine_distance",
    "operator_present",
]

FloatArray = npt.NDArray[np.float64]


def action_matrix(
    name: str,
    value: npt.ArrayLike,
    dtype: type = np.float64,
    *,
    finite: bool = True,
    error: type[Exception] = ValueError,
) -> np.ndarray:
    """A ``(T, dof)`` array (a ``(dof,)`` vector is one step), finite unless ``finite=False``."""
    try:
        arr = np.array(value, dtype=dtype)
    except (TypeError, ValueError) as err:
        raise error(f"{name} must be numeric, got {value!r}") from err
    if arr.ndim == 1:
        arr = arr[np.newaxis, :]
    if arr.ndim != 2 or arr.shape[1] == 0:
        raise error(f"{name} must have shape (T, dof) or (dof,), got shape {arr.shape}")
    if finite and dtype is np.float64 and not np.isfinite(arr).all():
        raise error(f"{name} must be finite (no NaN or inf)")
    return arr


def operator_present(
    h: FloatArray, *, error: type[Exception] = ValueError
) -> npt.NDArray[np.bool_]:
    """The steps with an operator: ``u_H`` not all NaN; the others must be finite."""
    present = ~np.isnan(h).all(axis=1)
    if not np.isfinite(h[present]).all():
        raise error(
            "u_h must be finite on the steps with an operator (a step without one is all NaN)"
        )
    return present


def _pair(
    u_h: npt.ArrayLike, u_con: npt.ArrayLike, *, finite: bool, error: type[Exception]
) -> tuple[FloatArray, FloatArray]:
    h = action_matrix("u_h", u_h, finite=finite, error=error)
    c = action_matrix("u_con", u_con, finite=finite, error=error)
    if h.shape != c.shape:
        raise error(f"u_h shape {h.shape} and u_con shape {c.shape} differ")
    return h, c


def _operator_steps(
    u_h: npt.ArrayLike, u_con: npt.ArrayLike, error: type[Exception]
) -> tuple[FloatArray, FloatArray]:
    """``u_h`` and ``u_con`` on the steps with an operator (both finite there)."""
    h, c = _pair(u_h, u_con, finite=False, error=error)
    present = operator_present(h, error=error)
    h, c = h[present], c[present]
    if not np.isfinite(c).all():
        raise error("u_con must be finite on the steps with an operator")
    return h, c


def cosine_distance(
    u_h: npt.ArrayLike, u_con: npt.ArrayLike, *, error: type[Exception] = ValueError
) -> FloatArray:
    """Eq. 7 per step: ``D = 1 - u_H·u_con / (|u_H| |u_con|)``, in [0, 2].

    Takes ``(T, dof)`` (or one ``(dof,)`` step) and returns ``(T,)``; inputs must be finite.
    Zero vectors, where Eq. 7 is 0/0: when both ``u_H`` and ``u_con`` are zero the command
    agrees with the (idle) operator, ``D = 0``; when exactly one is zero the command carries none
    of the operator's direction (MDA's zero fallback), or moves although the operator is idle,
    ``D = 1``, the value of orthogonal vectors.
    """
    h, c = _pair(u_h, u_con, finite=True, error=error)
    nh = np.linalg.norm(h, axis=1)
    nc = np.linalg.norm(c, axis=1)
    both = (nh > 0.0) & (nc > 0.0)
    cos = np.zeros(len(h))
    cos[both] = np.einsum("ij,ij->i", h[both], c[both]) / (nh[both] * nc[both])
    d = 1.0 - np.clip(cos, -1.0, 1.0)  # Eq. 7
    d[(nh == 0.0) & (nc == 0.0)] = 0.0
    return d


def mean_cosine_distance(
    u_h: npt.ArrayLike, u_con: npt.ArrayLike, *, error: type[Exception] = ValueError
) -> float:
    """Eq. 7 over a trial: the mean of the per-step cosine distances (zero vectors as in
    :func:`cosine_distance`) over the steps with an operator (``u_H`` not all NaN).

    NaN for a trial without such steps.
    """
    h, c = _operator_steps(u_h, u_con, error)
    if len(h) == 0:
        return math.nan
    return float(cosine_distance(h, c, error=error).mean())


def action_acceptance(
    u_h: npt.ArrayLike, u_con: npt.ArrayLike, *, error: type[Exception] = ValueError
) -> float:
    """Eq. 8, the paper's acceptance ratio: the share of a trial's steps whose command points
    the operator's way over the whole action vector, ``u_H·u_con > 0``, in [0, 1].

    A step with ``u_H = 0`` (operator idle, e.g. hand not tracked) has ``u_H·u_con = 0``: it
    counts, as not accepted (the paper's product, and the filter node's
    ``action_acceptance_eq8``). A step without an operator (``u_H`` all NaN) is left out.

    Returns:
        The share; NaN when no step has an operator (or ``T = 0``).
    """
    h, c = _operator_steps(u_h, u_con, error)
    if len(h) == 0:
        return math.nan
    return float(np.mean(np.einsum("ij,ij->i", h, c) > 0.0))  # Eq. 8
