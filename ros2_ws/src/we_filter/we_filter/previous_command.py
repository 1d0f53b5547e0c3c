"""The filter's previous command ``c0`` is the command sent (issue 18; the paper's Eq. 6).

Eq. 2 (``e_c``), Eq. 3 (``W_c``) and Eq. 6 (``rho = e_b (|c0 - h0| + tol)``) use ``c0``, "the
previous command sent to the robot". The core filters keep their own output as ``c0``; the node
sends something else whenever its safety layers act: the velocity clamp, the rate limiter, a stop
ramp, a repeat. :func:`set_previous_command` makes ``c0`` what was sent, per DOF, keeping ``h0``
and ``r0``; the session calls it for every command it publishes (:func:`we_filter.stage.send`),
so the node, the replay and the evaluation follow alike.

core.py has no public setter yet (its owner was asked for ``set_command``; see
/work/notes/h1_to_h3_c0_setter.md); until then this writes the previous-step state of
``we_filter.core._StatefulFilter`` in each representation that class keeps, and the session's
tests check the result against a filter whose own step produced that command.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from we_filter.core import _StatefulFilter

__all__ = ["set_previous_command"]


def set_previous_command(filt: Any, command: npt.ArrayLike) -> None:
    """``c0 := command`` (shape ``(dof,)``, finite) in ``filt``'s previous-step state; ``h0``
    and ``r0`` are kept. A command equal to the filter's own ``c0`` changes nothing, and so does
    a filter that is not one of core's (a test double keeps no ``c0``)."""
    if not isinstance(filt, _StatefulFilter):
        return
    c = np.array(command, dtype=np.float64) + 0.0  # -0.0 -> +0.0, as the filters store inputs
    c0 = filt._c0
    if isinstance(c0, tuple):  # the per-DOF float form (core.WEFilter): compared as floats
        if len(c0) == c.size and all(a == b for a, b in zip(c.tolist(), c0, strict=False)):
            return
    elif np.array_equal(c, np.asarray(c0, dtype=np.float64)):
        return
    h0 = np.broadcast_to(np.asarray(filt._h0, dtype=np.float64), c.shape)
    r0 = np.broadcast_to(np.asarray(filt._r0, dtype=np.float64), c.shape)
    with np.errstate(over="ignore", invalid="ignore"):  # as the filter's step (inputs near 1e308)
        if filt._equal_masses:  # the same expression as the filters' own (Eq. 3's E0)
            energy = filt._half_m_r * (c * c + h0 * h0)
        else:
            energy = filt._half_m_r * (c * c) + filt._half_m_h * (h0 * h0)
        filt._D0 = np.stack((r0 - h0, c - h0))
    filt._c0, filt._E0 = c, energy
    if hasattr(filt, "_prev"):  # the per-DOF float form of the same state (core.WEFilter)
        filt._prev = list(zip(*(filt._D0.tolist()), energy.tolist(), strict=True))
    if filt._shape is None:
        filt._shape = c.shape
