"""Loud failure for the parts of rclpy that the double does not implement.

A name that rclpy Jazzy has but the double lacks raises :class:`DoubleNotImplementedError`
(a ``NotImplementedError``) that names the missing piece; a name that rclpy does not have either
raises the ordinary ``AttributeError``, so ``hasattr`` keeps answering as it would with rclpy.
"""

from __future__ import annotations

import types
from collections.abc import Iterable
from typing import Any

__all__ = ["DoubleNotImplementedError", "mark_unimplemented", "module_getattr", "stub_module"]


class DoubleNotImplementedError(NotImplementedError):
    """rclpy has this, the in-memory double does not: test it against real rclpy."""

    def __init__(self, what: str) -> None:
        super().__init__(
            f"{what} exists in rclpy Jazzy but is not implemented by the in-memory rclpy double "
            "(tests/support/rclpy_double); implement it there or run this test against real rclpy"
        )


class _Unimplemented:
    """A descriptor that raises on every access, from the class or from an instance."""

    def __init__(self, owner: str, name: str) -> None:
        self._what = f"{owner}.{name}"

    def __get__(self, instance: Any, owner: type | None = None) -> Any:
        raise DoubleNotImplementedError(self._what)

    def __set__(self, instance: Any, value: Any) -> None:
        raise DoubleNotImplementedError(self._what)


def mark_unimplemented(cls: type, names: Iterable[str], owner: str | None = None) -> type:
    """Make every listed rclpy attribute of ``cls`` raise DoubleNotImplementedError."""
    label = owner or f"{cls.__module__.replace('rclpy_double', 'rclpy')}.{cls.__qualname__}"
    for name in names:
        if name in cls.__dict__:
            raise RuntimeError(f"{label}.{name} is implemented; remove it from the list")
        setattr(cls, name, _Unimplemented(label, name))
    return cls


def module_getattr(module_name: str, names: Iterable[str]):
    """A module-level ``__getattr__`` raising for the listed rclpy names of ``module_name``."""
    missing = frozenset(names)

    def getattr_(attr: str) -> Any:
        if attr in missing:
            raise DoubleNotImplementedError(f"{module_name}.{attr}")
        raise AttributeError(f"module '{module_name}' has no attribute '{attr}'")

    return getattr_


def stub_module(name: str) -> types.ModuleType:
    """A whole rclpy module the double lacks: every public attribute raises."""
    mod = types.ModuleType(name, f"Not implemented by the rclpy double: {name}.")
    mod.__path__ = []

    def getattr_(attr: str) -> Any:
        if attr.startswith("__"):
            raise AttributeError(attr)
        raise DoubleNotImplementedError(f"{name}.{attr}")

    mod.__getattr__ = getattr_  # type: ignore[method-assign]
    return mod
