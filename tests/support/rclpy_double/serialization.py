"""rclpy.serialization (Jazzy): CDR bytes of a message, through rosbags' Jazzy typestore."""

from __future__ import annotations

import array
from typing import Any

import numpy as np

from .messages import REGISTRY, _MessageBase, message_type_name
from .unimplemented import module_getattr

__all__ = ["deserialize_message", "serialize_message"]


def _to_rosbags(message: _MessageBase) -> Any:
    type_name = message_type_name(type(message))
    cls = REGISTRY.store.types[type_name]
    values = {}
    for name, _spec in REGISTRY.store.fielddefs[type_name][1]:
        if name == "structure_needs_at_least_one_member":
            values[name] = 0
            continue
        values[name] = _value_to_rosbags(getattr(message, name))
    return cls(**values)


def _value_to_rosbags(value: Any) -> Any:
    if isinstance(value, _MessageBase):
        return _to_rosbags(value)
    if isinstance(value, bytes):
        return value[0]
    if isinstance(value, array.array):
        return np.array(value, dtype=np.dtype(value.typecode))
    if isinstance(value, list):
        if value and isinstance(value[0], bytes):
            return np.array([v[0] for v in value], dtype=np.uint8)
        if value and isinstance(value[0], bool):
            return np.array(value, dtype=bool)
        return [_value_to_rosbags(v) for v in value]
    return value


def _from_rosbags(obj: Any, message_type: type) -> _MessageBase:
    kwargs = {}
    for field in message_type._fields:
        kwargs[field.name] = _value_from_rosbags(getattr(obj, field.name), field)
    return message_type(**kwargs)


def _value_from_rosbags(value: Any, field) -> Any:
    if field.kind == "msg":
        return _from_rosbags(value, field.msg_class)
    if field.kind == "base":
        if field.base == "byte":
            return bytes([int(value)])
        if field.base == "bool":
            return bool(value)
        if field.base in ("float32", "float64"):
            return float(value)
        if field.base in ("string", "wstring"):
            return str(value)
        return int(value)
    items = list(value)
    if "/" in field.base:
        items = [_from_rosbags(v, field.msg_class) for v in items]
    elif field.base == "byte":
        items = [bytes([int(v)]) for v in items]
    elif field.base == "bool":
        items = [bool(v) for v in items]
    elif field.base in ("float32", "float64"):
        items = [float(v) for v in items]
    elif field.base not in ("string", "wstring"):
        items = [int(v) for v in items]
    return items


def serialize_message(message) -> bytes:
    if not isinstance(message, _MessageBase):
        raise TypeError(f"serialize_message() needs a message of the double, got {message!r}")
    type_name = message_type_name(type(message))
    return bytes(REGISTRY.store.serialize_cdr(_to_rosbags(message), type_name))


def deserialize_message(serialized_message: bytes, message_type):
    type_name = message_type_name(message_type)
    obj = REGISTRY.store.deserialize_cdr(serialized_message, type_name)
    return _from_rosbags(obj, message_type)


__getattr__ = module_getattr("rclpy.serialization", [])
