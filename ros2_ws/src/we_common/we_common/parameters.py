"""The one parameter scheme of every node: a specification per parameter, declared once.

A package lists its node's parameters as :class:`ParameterSpec` values (name, ROS type, default,
range or choices, meaning, read-only), with defaults taken from its library's frozen config so
that no default or range is written twice. The same tuple then gives:

* the node's declarations: :func:`declare_parameters` (a ``ParameterDescriptor`` with range per
  parameter, :func:`descriptor`) returning the start-up values;
* the checks of tools that take ``-p NAME:=VALUE`` without rclpy: :func:`check_parameter` applies
  rclpy Jazzy's rules (exact types; a double's range endpoints pass with relative tolerance 1e-6,
  an integer's range is exact);
* the docs: :func:`markdown_table`, the parameter table of README and docs/ (a test compares them);
* the refusal of renamed names: a spec's ``former_names`` given at start-up (``-p OLD:=V`` or a
  params file) end the start with :class:`RenamedParameterError` naming the new name
  (:func:`refuse_former_names`), where rclpy alone would ignore an undeclared override silently.

This module imports rclpy only inside :func:`descriptor` and :func:`declare_parameters`.
"""

from __future__ import annotations

import array
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

__all__ = [
    "KINDS",
    "RANGE_REL_TOL",
    "ParameterSpec",
    "RenamedParameterError",
    "check_parameter",
    "check_parameters",
    "declare_parameters",
    "descriptor",
    "markdown_table",
    "refuse_former_names",
]

KINDS = ("double", "integer", "string", "bool", "double_array")

RANGE_REL_TOL = 1e-6
"""Relative tolerance with which rclpy lets a double pass its range endpoints."""

_KIND_TYPES: dict[str, type] = {"double": float, "integer": int, "string": str, "bool": bool}


class RenamedParameterError(ValueError):
    """A parameter was given by a name it no longer has; the message names the new one."""


@dataclass(frozen=True, slots=True)
class ParameterSpec:
    """One node parameter.

    ``kind`` is the ROS parameter type: one of :data:`KINDS`. ``bounds`` is the inclusive
    ``(from_value, to_value)`` range of a number (of every element of a ``double_array``),
    ``choices`` the allowed strings, ``length`` the required length of a ``double_array``.
    ``read_only`` parameters can only be set at start-up. ``former_names`` are the names the
    parameter had before it was renamed: given at start-up, they are refused naming ``name``.
    """

    name: str
    kind: str
    default: Any
    description: str
    bounds: tuple[float, float] | tuple[int, int] | None = None
    choices: tuple[str, ...] | None = None
    read_only: bool = False
    length: int | None = None
    former_names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.name in self.former_names:
            raise ValueError(f"parameter {self.name!r}: its own name is among its former names")
        if self.kind not in KINDS:
            raise ValueError(f"parameter {self.name!r}: kind {self.kind!r} is not one of {KINDS}")
        if self.bounds is not None and self.kind not in ("double", "integer", "double_array"):
            raise ValueError(f"parameter {self.name!r}: a {self.kind} has no range")
        if self.bounds is not None and not self.bounds[0] <= self.bounds[1]:
            raise ValueError(f"parameter {self.name!r}: range {self.bounds} is not (low, high)")
        if self.choices is not None and self.kind != "string":
            raise ValueError(
                f"parameter {self.name!r}: choices need kind 'string', not {self.kind!r}"
            )
        if self.length is not None and self.kind != "double_array":
            raise ValueError(
                f"parameter {self.name!r}: a length needs kind 'double_array', not {self.kind!r}"
            )
        # A default rclpy would refuse fails at import, not at the node's start-up.
        check_parameter(self, self.default)

    @property
    def constraints(self) -> str:
        """Human-readable constraints (the descriptor's ``additional_constraints``)."""
        parts = []
        if self.length is not None:
            parts.append(f"{self.length} values")
        if self.choices is not None:
            parts.append("one of " + ", ".join(self.choices))
        if self.bounds is not None:
            parts.append(f"in [{self.bounds[0]}, {self.bounds[1]}]")
        return ", ".join(parts)


def _within(value: float, low: float, high: float) -> bool:
    """rclpy's range rule: integers exactly, doubles with :data:`RANGE_REL_TOL` at the ends."""
    if low <= value <= high:
        return True
    if type(value) is int:
        return False
    return math.isclose(value, low, rel_tol=RANGE_REL_TOL) or math.isclose(
        value, high, rel_tol=RANGE_REL_TOL
    )


def check_parameter(spec: ParameterSpec, value: Any, error: type[Exception] = ValueError) -> Any:
    """Return ``value`` if valid for ``spec``, else raise ``error`` naming the parameter.

    Types are exact, as in rclpy: a ``double`` refuses ``1`` (write ``1.0``), an ``integer``
    refuses ``True``; a ``double_array`` takes a list, tuple or ``array.array`` of floats (what
    rclpy hands a parameter callback), returned as a tuple.
    """
    name = spec.name
    if spec.kind == "double_array":
        sequence = isinstance(value, list | tuple | array.array)
        if not sequence or any(type(v) is not float for v in value):
            raise error(f"parameter {name!r} = {value!r} is not a list of doubles")
        elements = tuple(value)
        if spec.length is not None and len(elements) != spec.length:
            raise error(f"parameter {name!r} = {value!r} has {len(elements)} values, expected "
                        f"{spec.length}")  # fmt: skip
        for v in elements:
            if not math.isfinite(v):
                raise error(f"parameter {name!r} = {value!r} has a value that is not finite")
            if spec.bounds is not None and not _within(v, *spec.bounds):
                raise error(f"parameter {name!r} = {value!r} has {v!r}, not {spec.constraints}")
        return elements
    expected = _KIND_TYPES[spec.kind]
    if type(value) is not expected:
        hint = " (write it with a decimal point, e.g. 1.0)" if spec.kind == "double" else ""
        raise error(
            f"parameter {name!r} = {value!r} has type {type(value).__name__}, "
            f"expected {spec.kind}{hint}"
        )
    if spec.kind == "double" and not math.isfinite(value):
        raise error(f"parameter {name!r} = {value!r} is not finite")
    if spec.bounds is not None and not _within(value, *spec.bounds):
        raise error(f"parameter {name!r} = {value!r} is not {spec.constraints}")
    if spec.choices is not None and value not in spec.choices:
        raise error(f"parameter {name!r} = {value!r} is not {spec.constraints}")
    return value


def check_parameters(
    specs: Sequence[ParameterSpec], values: Mapping[str, Any], error: type[Exception] = ValueError
) -> dict[str, Any]:
    """Every default of ``specs`` overridden by ``values``, each checked; unknown names refused."""
    by_name = {spec.name: spec for spec in specs}
    _refuse_renamed(specs, values, error)
    unknown = sorted(set(values) - set(by_name))
    if unknown:
        raise error(f"unknown parameter(s) {', '.join(map(repr, unknown))} (known: "
                    f"{', '.join(by_name)})")  # fmt: skip
    merged = {spec.name: spec.default for spec in specs} | dict(values)
    return {name: check_parameter(by_name[name], merged[name], error) for name in by_name}


def _renamed_message(spec: ParameterSpec, old: str) -> str:
    return f"parameter {old!r} was renamed {spec.name!r}: set {spec.name} instead"


def _refuse_renamed(
    specs: Iterable[ParameterSpec], given: Iterable[str], error: type[Exception]
) -> None:
    given = set(given)
    for spec in specs:
        for old in spec.former_names:
            if old in given:
                raise error(_renamed_message(spec, old))


def refuse_former_names(node: Any, specs: Iterable[ParameterSpec]) -> None:
    """Raise :class:`RenamedParameterError` if the rclpy ``node`` was started with a former name
    of one of ``specs`` (``-p OLD:=V`` or a params file entry for the node).

    rclpy ignores an override whose parameter is never declared, so the node's start-up
    overrides are read directly: ``Node._parameter_overrides`` (rclpy 7.1, Jazzy: the
    ``--ros-args`` and params-file values for this node, wildcards resolved).
    """
    _refuse_renamed(specs, getattr(node, "_parameter_overrides", {}), RenamedParameterError)


def descriptor(spec: ParameterSpec) -> Any:
    """The ``rcl_interfaces/ParameterDescriptor`` of ``spec`` (type, range, read-only)."""
    from rcl_interfaces.msg import (
        FloatingPointRange,
        IntegerRange,
        ParameterDescriptor,
        ParameterType,
    )

    types = {
        "double": ParameterType.PARAMETER_DOUBLE,
        "integer": ParameterType.PARAMETER_INTEGER,
        "string": ParameterType.PARAMETER_STRING,
        "bool": ParameterType.PARAMETER_BOOL,
        "double_array": ParameterType.PARAMETER_DOUBLE_ARRAY,
    }
    desc = ParameterDescriptor(
        name=spec.name,
        type=types[spec.kind],
        description=spec.description,
        additional_constraints=spec.constraints,
        read_only=spec.read_only,
    )
    if spec.bounds is not None and spec.kind == "double":
        low, high = spec.bounds
        desc.floating_point_range = [
            FloatingPointRange(from_value=float(low), to_value=float(high), step=0.0)
        ]
    elif spec.bounds is not None and spec.kind == "integer":
        low, high = spec.bounds
        desc.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=1)]
    return desc


def declare_parameters(node: Any, specs: Iterable[ParameterSpec]) -> dict[str, Any]:
    """Declare every spec on the rclpy ``node`` (with its descriptor) and return the start-up
    values, name to value; a ``double_array`` comes back as a tuple of floats.

    rclpy raises ``InvalidParameterValueException`` / ``InvalidParameterTypeException`` for a
    value outside a descriptor; ranges on array elements and lengths are not rclpy's to check:
    pass the values through :func:`check_parameters` (or the library config that does).
    A former name given at start-up raises :class:`RenamedParameterError` first
    (:func:`refuse_former_names`).
    """
    specs = tuple(specs)
    refuse_former_names(node, specs)
    values: dict[str, Any] = {}
    for spec in specs:
        default = list(spec.default) if spec.kind == "double_array" else spec.default
        value = node.declare_parameter(spec.name, default, descriptor(spec)).value
        values[spec.name] = tuple(float(v) for v in value) if spec.kind == "double_array" else value
    return values


def _cell(value: Any) -> str:
    if isinstance(value, str):
        return f'`"{value}"`'
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    if isinstance(value, list | tuple):
        return "`[" + ", ".join(repr(v) for v in value) + "]`"
    return f"`{value!r}`"


def markdown_table(specs: Iterable[ParameterSpec]) -> str:
    """The Markdown parameter table of ``specs``: name, type, default, constraints, meaning
    (read-only parameters marked); ends with a newline."""
    rows = ["| parameter | type | default | constraints | meaning |", "|---|---|---|---|---|"]
    for spec in specs:
        meaning = spec.description.replace("|", "\\|")
        if spec.read_only:
            meaning += " Read-only."
        rows.append(
            f"| `{spec.name}` | {spec.kind} | {_cell(spec.default)} | {spec.constraints} | "
            f"{meaning} |"
        )
    return "\n".join(rows) + "\n"
