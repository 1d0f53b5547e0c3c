"""Message type names (``pkg/msg/Name``) to the Python classes rclpy needs, and what can be bagged.

A recorder and a player move CDR bytes and never deserialise them, but rclpy still wants the
generated Python class of a topic's type to create the subscription or publisher, and a bag needs
the type's definition, which comes from the Jazzy typestore of ``we_bags.bag_io``. This module
imports message packages on demand (no rclpy), so a type from a package that is not installed is
a refusal with a reason, never a crash.
"""

from __future__ import annotations

import importlib
from functools import cache

from we_bags.bag_io import TYPESTORE

from we_bringup.errors import BringupError

__all__ = ["message_class", "type_problem"]


@cache
def message_class(msgtype: str) -> type:
    """The Python message class of ``msgtype``; :class:`BringupError` when there is none."""
    package, _, name = msgtype.rpartition("/")
    module_name = package.replace("/", ".")
    if not package or not name or module_name.count(".") != 1:
        raise BringupError(f"message type {msgtype!r} is not of the form package/msg/Name")
    try:
        module = importlib.import_module(module_name)
    except ImportError as err:
        raise BringupError(f"no Python module {module_name} for type {msgtype}: {err}") from err
    cls = getattr(module, name, None)
    if not isinstance(cls, type):
        raise BringupError(f"module {module_name} has no message class {name} ({msgtype})")
    return cls


def type_problem(msgtype: str) -> str | None:
    """Why ``msgtype`` cannot be bagged here (unknown to the Jazzy typestore, or no Python
    class), or ``None`` when it can."""
    if msgtype not in TYPESTORE.types:
        return "not a type of the Jazzy typestore (its definition cannot be written to the bag)"
    try:
        message_class(msgtype)
    except BringupError as err:
        return str(err)
    return None
