"""Build any filter of the project by its mode name (the node's and the evaluation's entry point).

Modes (docs/conventions.md):

* ``we``: :class:`~we_filter.core.WEFilter`;
* ``mda``: :class:`~we_filter.baselines.OCIPFilter` with ``post_rejection="zero"`` (the paper's
  MDA baseline);
* ``mda_per_dof``: the same with ``scope="component"``: Eq. 1's sign check per DOF, a zero per
  rejected DOF (a reading of the paper's Fig. 5, which shows separate rejections per DOF);
* ``mda_scaled``: ``mda`` with a unit-scaled dot product, each DOF divided by its speed scale
  (:data:`UNIT_SCALE`: the session's default limits, 0.5 m/s, 1 rad/s, 0.1 m/s), so that
  ``sum_i (h_i / s_i)(r_i / s_i) > 0`` compares fractions of the limits instead of adding m/s to
  rad/s;
* ``ocip_robot``: :class:`~we_filter.baselines.OCIPFilter` with ``post_rejection="robot"``
  (never-fail);
* ``mig``: :class:`~we_filter.baselines.MIGFilter`;
* ``passthrough``: :class:`~we_filter.baselines.PassThrough`;
* ``we_numeric``: :class:`~we_filter.numeric.NumericWEFilter`, Eq. 6 solved by SLSQP as the paper
  describes it (a reading for comparison, slow; imports SciPy when built, no other mode does);
* ``we_numeric_eps1e-6``, ``we_numeric_eps1e-3``: the same with ``epsilon`` 1e-6 or 1e-3 in the
  ``e_c`` denominator; ``we_numeric_tc``, ``we_numeric_tc_eps1e-6``, ``we_numeric_tc_eps1e-3``:
  solved by SciPy's trust-constr instead of SLSQP (the paper names no solver; much slower).
"""

from __future__ import annotations

import inspect
from typing import Any

from we_filter.baselines import MIGFilter, OCIPFilter, PassThrough
from we_filter.core import DEFAULT_DOF, WEFilter
from we_filter.errors import WEFilterError
from we_filter.numeric import NumericWEFilter

__all__ = ["MODES", "UNIT_SCALE", "Filter", "make_filter", "mode_parameters", "unit_weights"]

Filter = WEFilter | OCIPFilter | MIGFilter | PassThrough | NumericWEFilter

#: Speed scale per DOF of the whole action ``[vx, vy, vz, wx, wy, wz, g]`` for ``mda_scaled``:
#: the filter session's default limits ``max_linear`` (m/s), ``max_angular`` (rad/s) and
#: ``max_gripper`` (m/s).
UNIT_SCALE: tuple[float, ...] = (0.5, 0.5, 0.5, 1.0, 1.0, 1.0, 0.1)


def unit_weights(dof: int) -> tuple[float, ...]:
    """Weights ``1 / s_i**2`` of :data:`UNIT_SCALE` for a channel of ``dof`` DOF: 6 (the twist),
    7 (the whole action) or 1 (the gripper alone, where any weight gives the same sign).

    Raises:
        WEFilterError: another ``dof``.
    """
    scale = {6: UNIT_SCALE[:6], 7: UNIT_SCALE, 1: (1.0,)}.get(dof)
    if scale is None:
        raise WEFilterError(
            f"mode mda_scaled needs 1, 6 or 7 DOF (gripper, twist, both); got {dof}"
        )
    return tuple(1.0 / s**2 for s in scale)


# mode -> (class, parameters fixed by the mode; a callable is called with the DOF)
_SPECS: dict[str, tuple[type, dict[str, Any]]] = {
    "we": (WEFilter, {}),
    "mda": (OCIPFilter, {"post_rejection": "zero"}),
    "mda_per_dof": (OCIPFilter, {"post_rejection": "zero", "scope": "component"}),
    "mda_scaled": (OCIPFilter, {"post_rejection": "zero", "weights": unit_weights}),
    "ocip_robot": (OCIPFilter, {"post_rejection": "robot"}),
    "mig": (MIGFilter, {}),
    "passthrough": (PassThrough, {}),
    "we_numeric": (NumericWEFilter, {}),
    # The solver comparison: Eq. 6 with epsilon > 0 in the e_c denominator, and by trust-constr.
    "we_numeric_eps1e-6": (NumericWEFilter, {"epsilon": 1e-6}),
    "we_numeric_eps1e-3": (NumericWEFilter, {"epsilon": 1e-3}),
    "we_numeric_tc": (NumericWEFilter, {"method": "trust-constr"}),
    "we_numeric_tc_eps1e-6": (NumericWEFilter, {"method": "trust-constr", "epsilon": 1e-6}),
    "we_numeric_tc_eps1e-3": (NumericWEFilter, {"method": "trust-constr", "epsilon": 1e-3}),
}

MODES: tuple[str, ...] = tuple(_SPECS)


def _spec(mode: str) -> tuple[type, dict[str, Any]]:
    try:
        return _SPECS[mode]
    except (KeyError, TypeError) as err:
        raise WEFilterError(
            f"unknown filter mode {mode!r}; expected one of {', '.join(MODES)}"
        ) from err


def mode_parameters(mode: str) -> tuple[str, ...]:
    """Names of the keyword parameters ``make_filter(mode, dof, **params)`` accepts for ``mode``."""
    cls, fixed = _spec(mode)
    names = inspect.signature(cls.__init__).parameters
    return tuple(n for n in names if n not in ("self", "dof") and n not in fixed)


def make_filter(mode: str, dof: int = DEFAULT_DOF, **params: Any) -> Filter:
    """A new filter for ``mode`` with ``dof`` degrees of freedom and its keyword ``params``.

    Raises:
        WEFilterError: unknown mode, a parameter the mode does not take (named, with the ones it
            does take), or a bad parameter value.
    """
    cls, fixed = _spec(mode)
    allowed = mode_parameters(mode)
    unknown = sorted(set(params) - set(allowed))
    if unknown:
        raise WEFilterError(
            f"filter mode {mode!r} does not take parameter(s) {', '.join(unknown)}; "
            f"it takes: {', '.join(allowed) or 'none'}"
        )
    fixed = {k: v(dof) if callable(v) else v for k, v in fixed.items()}
    return cls(dof, **fixed, **params)
