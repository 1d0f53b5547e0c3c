"""Checks of configuration values shared by the packages' frozen configs (no I/O).

Each function returns the value as a float (a tuple of floats, an array, an int, an instance)
or raises ``error`` (the caller's package exception type) with a message that names the value:
``name`` is the field or parameter the caller checks. A package binds its own type once, e.g.
``_finite = functools.partial(finite_number, error=PolicyError)``. :class:`Verdict` is the
sessions' answer to one input message: taken, or refused with the reason the node logs.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np
import numpy.typing as npt

__all__ = [
    "Verdict",
    "finite_array",
    "finite_number",
    "finite_vector",
    "instance_of",
    "int_at_least",
    "non_negative_number",
    "positive_number",
]

T = TypeVar("T")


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


def finite_array(
    name: str,
    value: Any,
    shape: tuple[int, ...],
    error: type[Exception] = ValueError,
    what: str = "",
) -> npt.NDArray[np.float64]:
    """``value`` as a float64 array of ``shape`` with finite entries; the message says what it
    must be (``what``, default ``"N finite numbers"``) and shows the value."""
    what = what or f"{math.prod(shape)} finite numbers"
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise error(f"{name} must be {what}, got {value!r}") from err
    if array.shape != shape or not np.all(np.isfinite(array)):
        raise error(f"{name} must be {what}, got {value!r}")
    return array


def int_at_least(name: str, value: Any, low: int, error: type[Exception] = ValueError) -> int:
    """``value`` (an int or a numpy integer, never a bool) as an int >= ``low``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < low:
        raise error(f"{name} must be an int >= {low}, got {value!r}")
    return int(value)


def instance_of(
    name: str,
    value: Any,
    kind: type[T],
    error: type[Exception] = TypeError,
    default: Callable[[], T] | None = None,
) -> T:
    """``value`` if it is a ``kind``; ``default()`` when it is None and a ``default`` is given
    (a config left out is the default config)."""
    if value is None and default is not None:
        return default()
    if not isinstance(value, kind):
        raise error(f"{name} must be a {kind.__name__}, got {type(value).__name__}")
    return value
