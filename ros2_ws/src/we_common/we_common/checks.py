"""Checks of configuration values shared by the packages' frozen configs (no I/O).

Each function returns the value as a float (or a tuple of floats) or raises ``error`` (the
caller's package exception type) with a message that names the value: ``name`` is the field or
parameter the caller checks. :class:`Verdict` is the sessions' answer to one input message:
taken, or refused with the reason the node logs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

__all__ = ["Verdict", "finite_number", "finite_vector", "non_negative_number", "positive_number"]


@dataclass(frozen=True)
class Verdict:
    """Whether a session took an input: ``accepted``, or refused with a ``reason`` naming the
    offending value."""

    accepted: bool
    reason: str = ""


def finite_number(name: str, value: Any, error: type[Exception] = ValueError) -> float:
    """``value`` as a finite float."""
    try:
        number = float(value)
    except (TypeError, ValueError) as err:
        raise error(f"{name} must be a number, got {value!r}") from err
    if not math.isfinite(number):
        raise error(f"{name} must be finite, got {value!r}")
    return number


def positive_number(name: str, value: Any, error: type[Exception] = ValueError) -> float:
    """``value`` as a finite float > 0."""
    number = finite_number(name, value, error)
    if number <= 0.0:
        raise error(f"{name} must be > 0, got {value!r}")
    return number


def non_negative_number(name: str, value: Any, error: type[Exception] = ValueError) -> float:
    """``value`` as a finite float >= 0."""
    number = finite_number(name, value, error)
    if number < 0.0:
        raise error(f"{name} must be >= 0, got {value!r}")
    return number


def finite_vector(
    name: str, value: Any, size: int, error: type[Exception] = ValueError
) -> tuple[float, ...]:
    """``value`` as a tuple of ``size`` finite floats; elements are named ``name[i]``."""
    try:
        items = tuple(value)
    except TypeError as err:
        raise error(f"{name} must be a sequence of {size} numbers, got {value!r}") from err
    if len(items) != size:
        raise error(f"{name} must have {size} entries, got {len(items)}: {value!r}")
    return tuple(finite_number(f"{name}[{i}]", v, error) for i, v in enumerate(items))
