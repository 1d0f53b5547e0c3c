"""Message and service classes of the double, generated from rosbags' ROS 2 Jazzy typestore.

The classes behave like rosidl_generator_py's: keyword-only constructors with ROS defaults,
type-checked attribute assignment (a float64 field rejects an int and a str, a fixed array
becomes a ``numpy.ndarray``, a numeric sequence an ``array.array`` and every other sequence a
``list``; numpy arrays are refused for sequences as rclpy does), ``__eq__``, ``__repr__``,
``get_fields_and_field_types()`` and the message constants (a ``byte`` constant is ``bytes``,
as in rclpy: ``DiagnosticStatus.OK == b'\\x00'``).

Services are not in the typestore; their definitions are transcribed below from the .srv files.
"""

from __future__ import annotations

import array
import math
import types
from collections import UserList, UserString
from collections.abc import Sequence, Set
from typing import Any

import numpy as np
from rosbags.typesys import Stores, get_typestore

from .unimplemented import mark_unimplemented

__all__ = [
    "MESSAGE_PACKAGES",
    "SERVICE_PACKAGES",
    "MessageFieldError",
    "is_message_class",
    "is_service_class",
    "message_type_name",
    "package_modules",
]

MESSAGE_PACKAGES = (
    "builtin_interfaces",
    "std_msgs",
    "geometry_msgs",
    "sensor_msgs",
    "diagnostic_msgs",
    "rcl_interfaces",
    "rosgraph_msgs",
)
SERVICE_PACKAGES = ("std_srvs",)

_EMPTY_MEMBER = "structure_needs_at_least_one_member"

# The typestore ships messages only, so the services are transcribed from their .srv files.
# Each side is a list of (name, type) in .msg syntax ("bool", "string[]", "pkg/msg/Type[]"),
# and constants are (name, type, value).
_ServiceSide = list[tuple[str, str]]
_SERVICE_DEFINITIONS: dict[str, tuple[_ServiceSide, _ServiceSide]] = {
    # ros2/common_interfaces (jazzy) std_srvs/srv/Empty.srv: "---"
    "std_srvs/srv/Empty": ([], []),
    # std_srvs/srv/Trigger.srv: "---" / "bool success" / "string message"
    "std_srvs/srv/Trigger": ([], [("success", "bool"), ("message", "string")]),
    # std_srvs/srv/SetBool.srv: "bool data" / "---" / "bool success" / "string message"
    "std_srvs/srv/SetBool": ([("data", "bool")], [("success", "bool"), ("message", "string")]),
    # ros2/rcl_interfaces (jazzy) rcl_interfaces/srv/GetParameters.srv:
    # "string[] names" / "---" / "ParameterValue[] values"
    "rcl_interfaces/srv/GetParameters": (
        [("names", "string[]")],
        [("values", "rcl_interfaces/msg/ParameterValue[]")],
    ),
    # rcl_interfaces/srv/GetParameterTypes.srv: "string[] names" / "---" / "uint8[] types"
    "rcl_interfaces/srv/GetParameterTypes": ([("names", "string[]")], [("types", "uint8[]")]),
    # rcl_interfaces/srv/SetParameters.srv:
    # "Parameter[] parameters" / "---" / "SetParametersResult[] results"
    "rcl_interfaces/srv/SetParameters": (
        [("parameters", "rcl_interfaces/msg/Parameter[]")],
        [("results", "rcl_interfaces/msg/SetParametersResult[]")],
    ),
    # rcl_interfaces/srv/SetParametersAtomically.srv:
    # "Parameter[] parameters" / "---" / "SetParametersResult result"
    "rcl_interfaces/srv/SetParametersAtomically": (
        [("parameters", "rcl_interfaces/msg/Parameter[]")],
        [("result", "rcl_interfaces/msg/SetParametersResult")],
    ),
    # rcl_interfaces/srv/ListParameters.srv: "uint64 DEPTH_RECURSIVE=0" / "string[] prefixes" /
    # "uint64 depth" / "---" / "ListParametersResult result"
    "rcl_interfaces/srv/ListParameters": (
        [("prefixes", "string[]"), ("depth", "uint64")],
        [("result", "rcl_interfaces/msg/ListParametersResult")],
    ),
    # rcl_interfaces/srv/DescribeParameters.srv:
    # "string[] names" / "---" / "ParameterDescriptor[] descriptors"
    "rcl_interfaces/srv/DescribeParameters": (
        [("names", "string[]")],
        [("descriptors", "rcl_interfaces/msg/ParameterDescriptor[]")],
    ),
}
_SERVICE_CONSTANTS: dict[str, list[tuple[str, str, object]]] = {
    "rcl_interfaces/srv/ListParameters_Request": [("DEPTH_RECURSIVE", "uint64", 0)],
}

_FLOAT_LIMITS = {"float32": 3.402823466e38, "float64": 1.7976931348623157e308}
_INT_LIMITS = {
    "int8": (-(2**7), 2**7),
    "uint8": (0, 2**8),
    "char": (0, 2**8),  # rosidl maps a .msg char to IDL uint8
    "int16": (-(2**15), 2**15),
    "uint16": (0, 2**16),
    "int32": (-(2**31), 2**31),
    "uint32": (0, 2**32),
    "int64": (-(2**63), 2**63),
    "uint64": (0, 2**64),
}
_TYPECODES = {
    "float32": "f",
    "float64": "d",
    "int8": "b",
    "uint8": "B",
    "char": "B",
    "int16": "h",
    "uint16": "H",
    "int32": "i",
    "uint32": "I",
    "int64": "q",
    "uint64": "Q",
}
_DTYPES = {name: np.dtype(code) for name, code in _TYPECODES.items()}
_IDL_NAMES = {
    "float32": "float",
    "float64": "double",
    "byte": "octet",
    "char": "uint8",
    "bool": "boolean",
}


class MessageFieldError(AssertionError):
    """A value that the field's ROS type does not accept (rclpy raises AssertionError too)."""


# --------------------------------------------------------------------------------------------
# Field specifications


class _Field:
    """One field: its checks, default and IDL type string."""

    def __init__(self, name: str, kind: str, base: str, bound: int, resolve) -> None:
        self.name = name
        self.kind = kind  # "base", "msg", "array", "sequence"
        self.base = base  # primitive name or "pkg/msg/Type"
        self.bound = bound  # string bound for base strings, length for arrays/sequences
        self._resolve = resolve
        self.slot = "_" + name
        # Immutable defaults (numbers, strings, bytes) are shared instead of rebuilt.
        self.constant_default = kind == "base" and "/" not in base
        self.default_value = self._scalar_default() if self.constant_default else None

    # The class of a nested message, looked up lazily so definitions may refer forward.
    @property
    def msg_class(self) -> type:
        return self._resolve(self.base)

    def idl_type(self) -> str:
        if "/" in self.base:
            pkg, _, typ = self.base.split("/")
            elem = f"{pkg}/{typ}"
        else:
            elem = _IDL_NAMES.get(self.base, self.base)
            if self.base == "string" and self.kind == "base" and self.bound:
                elem = f"string<{self.bound}>"
        if self.kind == "array":
            return f"{elem}[{self.bound}]"
        if self.kind == "sequence":
            return f"sequence<{elem}, {self.bound}>" if self.bound else f"sequence<{elem}>"
        return elem

    # -- defaults ----------------------------------------------------------------------------
    def _scalar_default(self) -> Any:
        if "/" in self.base:
            return self.msg_class()
        if self.base == "bool":
            return False
        if self.base == "byte":
            return b"\x00"
        if self.base in ("string", "wstring"):
            return ""
        if self.base in _FLOAT_LIMITS:
            return 0.0
        return 0

    def default(self) -> Any:
        if self.kind in ("base", "msg"):
            return self._scalar_default()
        if self.kind == "array":
            if self.base in _DTYPES:
                return np.zeros(self.bound, dtype=_DTYPES[self.base])
            return [self._scalar_default() for _ in range(self.bound)]
        if self.base in _TYPECODES:
            return array.array(_TYPECODES[self.base])
        return []

    # -- checks ------------------------------------------------------------------------------
    def _element_ok(self, value: Any) -> bool:
        base = self.base
        if "/" in base:
            return isinstance(value, self.msg_class)
        if base == "bool":
            return isinstance(value, bool)
        if base == "byte":
            return isinstance(value, bytes | bytearray) and len(value) == 1
        if base in ("string", "wstring"):
            if not isinstance(value, str):
                return False
            return not (self.kind == "base" and self.bound and len(value) > self.bound)
        if base in _FLOAT_LIMITS:
            limit = _FLOAT_LIMITS[base]
            # rclpy's check: NaN passes (its comparisons are false), +-inf passes explicitly.
            return isinstance(value, float) and (
                math.isinf(value) or not (value < -limit or value > limit)
            )
        low, high = _INT_LIMITS[base]
        return isinstance(value, int) and low <= value < high

    def _expected(self) -> str:
        if "/" in self.base:
            return f"of type '{self.base.split('/')[-1]}'"
        if self.base == "byte":
            return "of type 'bytes' of length 1"
        if self.base in _FLOAT_LIMITS:
            return f"of type 'float' in [-{_FLOAT_LIMITS[self.base]}, {_FLOAT_LIMITS[self.base]}]"
        if self.base in _INT_LIMITS:
            low, high = _INT_LIMITS[self.base]
            return f"of type 'int' in [{low}, {high - 1}]"
        if self.base in ("string", "wstring"):
            if self.kind == "base" and self.bound:
                return f"of type 'str' with length <= {self.bound}"
            return "of type 'str'"
        return f"of type '{self.base}'"

    def _fail(self, value: Any, what: str) -> MessageFieldError:
        return MessageFieldError(
            f"The '{self.name}' field ({self.idl_type()}) must be {what}; got {value!r}"
        )

    def coerce(self, value: Any) -> Any:
        """Return the value to store, or raise MessageFieldError as rclpy's setters do."""
        if self.kind in ("base", "msg"):
            if not self._element_ok(value):
                raise self._fail(value, self._expected())
            return value
        if self.kind == "array" and self.base in _DTYPES and isinstance(value, np.ndarray):
            if value.dtype != _DTYPES[self.base] or value.size != self.bound:
                raise self._fail(
                    value, f"a numpy.ndarray of dtype {_DTYPES[self.base]} and size {self.bound}"
                )
            return value
        if self.kind == "sequence" and self.base in _TYPECODES and isinstance(value, array.array):
            if value.typecode != _TYPECODES[self.base]:
                raise self._fail(value, f"an array.array of typecode '{_TYPECODES[self.base]}'")
            if self.bound and len(value) > self.bound:
                raise self._fail(value, f"at most {self.bound} elements long")
            return value
        is_seq = isinstance(value, Sequence | Set | UserList) and not isinstance(
            value, str | UserString
        )
        if not is_seq:
            raise self._fail(value, f"a set or sequence with each value {self._expected()}")
        items = list(value)
        if self.kind == "array" and len(items) != self.bound:
            raise self._fail(value, f"a sequence of exactly {self.bound} elements")
        if self.kind == "sequence" and self.bound and len(items) > self.bound:
            raise self._fail(value, f"a sequence of at most {self.bound} elements")
        if not all(self._element_ok(v) for v in items):
            raise self._fail(value, f"a set or sequence with each value {self._expected()}")
        if self.kind == "array" and self.base in _DTYPES:
            return np.array(items, dtype=_DTYPES[self.base])
        if self.kind == "sequence" and self.base in _TYPECODES:
            return array.array(_TYPECODES[self.base], items)
        return items


def _values_equal(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return bool(np.array_equal(np.asarray(a), np.asarray(b)))
    return a == b


# --------------------------------------------------------------------------------------------
# Class generation


class _MessageBase:
    """Behaviour shared by every generated message class."""

    __slots__ = ()
    _fields: tuple[_Field, ...] = ()
    _field_names: frozenset[str] = frozenset()
    _fields_and_field_types: dict[str, str] = {}  # noqa: RUF012 (replaced per class)
    _type_name = ""

    def __init__(self, **kwargs: Any) -> None:
        if kwargs:
            unknown = kwargs.keys() - self._field_names
            if unknown:
                raise AssertionError(
                    "Invalid arguments passed to constructor: " + ", ".join(sorted(unknown))
                )
        for field in self._fields:
            if field.name in kwargs:
                setattr(self, field.name, kwargs[field.name])
            elif field.constant_default:
                object.__setattr__(self, field.slot, field.default_value)
            else:
                object.__setattr__(self, field.slot, field.default())

    @classmethod
    def get_fields_and_field_types(cls) -> dict[str, str]:
        return dict(cls._fields_and_field_types)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, self.__class__):
            return False
        return all(
            _values_equal(getattr(self, f.name), getattr(other, f.name)) for f in self._fields
        )

    __hash__ = None  # type: ignore[assignment]  # rclpy messages are unhashable too

    def __repr__(self) -> str:
        pkg, _, name = self._type_name.split("/")
        args = ", ".join(f"{f.name}={getattr(self, f.name)!r}" for f in self._fields)
        return f"{pkg}.{_}.{name}({args})"

    def __deepcopy__(self, memo):
        cls = self.__class__
        clone = cls.__new__(cls)
        get = object.__getattribute__
        put = object.__setattr__
        for f in self._fields:
            value = get(self, f.slot)
            if f.kind == "msg":
                value = value.__deepcopy__(memo)
            elif isinstance(value, np.ndarray):
                value = value.copy()
            elif isinstance(value, array.array):
                value = array.array(value.typecode, value)
            elif isinstance(value, list):
                value = [v.__deepcopy__(memo) if isinstance(v, _MessageBase) else v for v in value]
            put(clone, f.slot, value)
        return clone

    def __copy__(self):
        clone = self.__class__.__new__(self.__class__)
        for f in self._fields:
            object.__setattr__(clone, "_" + f.name, getattr(self, f.name))
        return clone


mark_unimplemented(_MessageBase, ["SLOT_TYPES"], owner="rosidl generated message")


def _make_property(field: _Field) -> property:
    slot = "_" + field.name

    def getter(self):
        return object.__getattribute__(self, slot)

    def setter(self, value):
        object.__setattr__(self, slot, field.coerce(value))

    return property(getter, setter, doc=f"{field.name}: {field.idl_type()}")


def _constant_value(typ: str, value: Any) -> Any:
    if typ == "byte":
        return bytes([value])
    return value


def _build_class(type_name: str, consts: list, fields: list[_Field]) -> type:
    pkg, sub, name = type_name.split("/")
    namespace: dict[str, Any] = {
        "__slots__": tuple("_" + f.name for f in fields),
        "__module__": f"{pkg}.{sub}",
        "__qualname__": name,
        "_fields": tuple(fields),
        "_field_names": frozenset(f.name for f in fields),
        "_fields_and_field_types": {f.name: f.idl_type() for f in fields},
        "_type_name": type_name,
    }
    for f in fields:
        namespace[f.name] = _make_property(f)
    for cname, ctype, cvalue in consts:
        namespace[cname] = _constant_value(ctype, cvalue)
    return type(name, (_MessageBase,), namespace)


class _Registry:
    """Builds message classes on first use from the Jazzy typestore definitions."""

    def __init__(self) -> None:
        self._store = get_typestore(Stores.ROS2_JAZZY)
        self._classes: dict[str, type] = {}
        self._modules: dict[str, types.ModuleType] = {}

    @property
    def store(self):
        return self._store

    def _field(self, name: str, spec: tuple) -> _Field:
        nodetype, detail = spec
        kind = nodetype.name.lower()
        if kind == "base":
            return _Field(name, "base", detail[0], detail[1], self.get)
        if kind == "name":
            return _Field(name, "msg", detail, 0, self.get)
        (sub_nodetype, sub_detail), bound = detail
        base = sub_detail[0] if sub_nodetype.name == "BASE" else sub_detail
        return _Field(name, "array" if kind == "array" else "sequence", base, bound, self.get)

    def get(self, type_name: str) -> type:
        cls = self._classes.get(type_name)
        if cls is None:
            consts, defs = self._store.fielddefs[type_name]
            fields = [self._field(n, s) for n, s in defs if n != _EMPTY_MEMBER]
            cls = _build_class(type_name, consts, fields)
            self._classes[type_name] = cls
        return cls

    def _srv_field(self, name: str, spec: str) -> _Field:
        """A field from .srv syntax: ``T``, ``T[]`` or ``T[N]`` with T a primitive or a msg."""
        base, bracket, rest = spec.partition("[")
        is_msg = "/" in base
        if not bracket:
            return _Field(name, "msg" if is_msg else "base", base, 0, self.get)
        size = rest.rstrip("]")
        kind = "array" if size else "sequence"
        return _Field(name, kind, base, int(size) if size else 0, self.get)

    def get_service(self, type_name: str) -> type:
        cls = self._classes.get(type_name)
        if cls is None:
            request_defs, response_defs = _SERVICE_DEFINITIONS[type_name]
            pkg, _, name = type_name.split("/")
            parts = {}
            for suffix, defs in (("Request", request_defs), ("Response", response_defs)):
                part_name = f"{type_name}_{suffix}"
                fields = [self._srv_field(n, t) for n, t in defs]
                consts = _SERVICE_CONSTANTS.get(part_name, [])
                parts[suffix] = _build_class(part_name, consts, fields)
                self._classes[part_name] = parts[suffix]
            cls = type(
                name,
                (),
                {
                    "__module__": f"{pkg}.srv",
                    "__qualname__": name,
                    "Request": parts["Request"],
                    "Response": parts["Response"],
                    "_type_name": type_name,
                    "__doc__": f"{type_name} (transcribed from the .srv file).",
                },
            )
            self._classes[type_name] = cls
        return cls

    def module(self, name: str) -> types.ModuleType:
        """The module ``pkg``, ``pkg.msg`` or ``pkg.srv``, its classes built on access."""
        mod = self._modules.get(name)
        if mod is not None:
            return mod
        parts = name.split(".")
        mod = types.ModuleType(name, f"rclpy_double stand-in for the {name} interfaces.")
        mod.__dict__["__rclpy_double__"] = True
        if len(parts) == 1:
            mod.__path__ = []  # a package, so that `import pkg.msg` works
            self._modules[name] = mod
            for sub in ("msg", "srv"):
                if self._has_interfaces(name, sub):
                    setattr(mod, sub, self.module(f"{name}.{sub}"))
            return mod
        pkg, sub = parts
        names = self._interface_names(pkg, sub)
        getter = self.get if sub == "msg" else self.get_service

        def module_getattr(attr: str, _pkg=pkg, _sub=sub, _names=names, _getter=getter):
            if attr in _names:
                value = _getter(f"{_pkg}/{_sub}/{attr}")
                setattr(mod, attr, value)
                return value
            raise AttributeError(f"module '{_pkg}.{_sub}' has no attribute '{attr}'")

        mod.__getattr__ = module_getattr  # type: ignore[method-assign]
        mod.__all__ = sorted(names)
        self._modules[name] = mod
        return mod

    def _interface_names(self, pkg: str, sub: str) -> set[str]:
        source = self._store.fielddefs if sub == "msg" else _SERVICE_DEFINITIONS
        prefix = f"{pkg}/{sub}/"
        return {k[len(prefix) :] for k in source if k.startswith(prefix)}

    def _has_interfaces(self, pkg: str, sub: str) -> bool:
        return bool(self._interface_names(pkg, sub))


REGISTRY = _Registry()


def package_modules() -> dict[str, types.ModuleType]:
    """Every interface module of the double, keyed by the name it takes in sys.modules."""
    out: dict[str, types.ModuleType] = {}
    for pkg in MESSAGE_PACKAGES + SERVICE_PACKAGES:
        out[pkg] = REGISTRY.module(pkg)
        for sub in ("msg", "srv"):
            if hasattr(out[pkg], sub):
                out[f"{pkg}.{sub}"] = getattr(out[pkg], sub)
    return out


def msg(type_name: str) -> type:
    """The double's class for ``pkg/msg/Type`` (used by the double's own modules)."""
    return REGISTRY.get(type_name)


def is_message_class(obj: Any) -> bool:
    return isinstance(obj, type) and issubclass(obj, _MessageBase)


def is_service_class(obj: Any) -> bool:
    return (
        isinstance(obj, type)
        and is_message_class(getattr(obj, "Request", None))
        and is_message_class(getattr(obj, "Response", None))
    )


def message_type_name(cls: type) -> str:
    """``pkg/msg/Type`` for a class of the double or, by its module path, of real rclpy."""
    name = getattr(cls, "_type_name", None)
    if name:
        return name
    module = cls.__module__.split(".")
    return f"{module[0]}/{module[1]}/{cls.__name__}"
