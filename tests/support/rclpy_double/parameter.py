"""rclpy.parameter (Jazzy): Parameter, Parameter.Type and the value conversions."""

from __future__ import annotations

import array
from enum import Enum

import yaml

from .messages import msg
from .unimplemented import module_getattr

__all__ = [
    "PARAMETER_SEPARATOR_STRING",
    "Parameter",
    "get_parameter_value",
    "parameter_value_to_python",
]

PARAMETER_SEPARATOR_STRING = "."

_ParameterType = msg("rcl_interfaces/msg/ParameterType")
_ParameterValue = msg("rcl_interfaces/msg/ParameterValue")
_ParameterMsg = msg("rcl_interfaces/msg/Parameter")

_VALUE_FIELDS = {
    1: "bool_value",
    2: "integer_value",
    3: "double_value",
    4: "string_value",
    5: "byte_array_value",
    6: "bool_array_value",
    7: "integer_array_value",
    8: "double_array_value",
    9: "string_array_value",
}


class Parameter:
    class Type(Enum):
        NOT_SET = _ParameterType.PARAMETER_NOT_SET
        BOOL = _ParameterType.PARAMETER_BOOL
        INTEGER = _ParameterType.PARAMETER_INTEGER
        DOUBLE = _ParameterType.PARAMETER_DOUBLE
        STRING = _ParameterType.PARAMETER_STRING
        BYTE_ARRAY = _ParameterType.PARAMETER_BYTE_ARRAY
        BOOL_ARRAY = _ParameterType.PARAMETER_BOOL_ARRAY
        INTEGER_ARRAY = _ParameterType.PARAMETER_INTEGER_ARRAY
        DOUBLE_ARRAY = _ParameterType.PARAMETER_DOUBLE_ARRAY
        STRING_ARRAY = _ParameterType.PARAMETER_STRING_ARRAY

        @classmethod
        def from_parameter_value(cls, parameter_value):
            """The Parameter.Type of a Python value; TypeError if it has none."""
            if parameter_value is None:
                return Parameter.Type.NOT_SET
            if isinstance(parameter_value, bool):
                return Parameter.Type.BOOL
            if isinstance(parameter_value, int):
                return Parameter.Type.INTEGER
            if isinstance(parameter_value, float):
                return Parameter.Type.DOUBLE
            if isinstance(parameter_value, str):
                return Parameter.Type.STRING
            if isinstance(parameter_value, list | tuple | array.array):
                if all(isinstance(v, bytes) for v in parameter_value):
                    return Parameter.Type.BYTE_ARRAY
                if all(isinstance(v, bool) for v in parameter_value):
                    return Parameter.Type.BOOL_ARRAY
                if all(isinstance(v, int) for v in parameter_value):
                    return Parameter.Type.INTEGER_ARRAY
                if all(isinstance(v, float) for v in parameter_value):
                    return Parameter.Type.DOUBLE_ARRAY
                if all(isinstance(v, str) for v in parameter_value):
                    return Parameter.Type.STRING_ARRAY
                raise TypeError(
                    "The given value is not a list of one of the allowed types"
                    f" '{parameter_value}'."
                )
            raise TypeError(f"The given value is not one of the allowed types '{parameter_value}'.")

        def check(self, parameter_value) -> bool:
            T = Parameter.Type
            seq = (list, tuple)
            checks = {
                T.NOT_SET: lambda v: v is None,
                T.BOOL: lambda v: isinstance(v, bool),
                T.INTEGER: lambda v: isinstance(v, int),
                T.DOUBLE: lambda v: isinstance(v, float),
                T.STRING: lambda v: isinstance(v, str),
                T.BYTE_ARRAY: lambda v: isinstance(v, seq)
                and all(isinstance(x, bytes) and len(x) == 1 for x in v),
                T.BOOL_ARRAY: lambda v: isinstance(v, seq) and all(isinstance(x, bool) for x in v),
                T.INTEGER_ARRAY: lambda v: isinstance(v, (*seq, array.array))
                and all(isinstance(x, int) for x in v),
                T.DOUBLE_ARRAY: lambda v: isinstance(v, (*seq, array.array))
                and all(isinstance(x, float) for x in v),
                T.STRING_ARRAY: lambda v: isinstance(v, seq) and all(isinstance(x, str) for x in v),
            }
            return checks[self](parameter_value)

    @classmethod
    def from_parameter_msg(cls, param_msg) -> Parameter:
        type_ = Parameter.Type(value=param_msg.value.type)
        value = None
        if type_ is not Parameter.Type.NOT_SET:
            value = getattr(param_msg.value, _VALUE_FIELDS[type_.value])
            if isinstance(value, array.array):
                value = list(value)
        return cls(param_msg.name, type_, value)

    def __init__(self, name: str, type_: Parameter.Type | None = None, value=None) -> None:
        if type_ is None:
            type_ = Parameter.Type.from_parameter_value(value)
        if not isinstance(type_, Parameter.Type):
            raise TypeError(f"type must be an instance of '{Parameter.Type!r}'")
        if not type_.check(value):
            raise ValueError(f"Type '{type_}' and value '{value}' do not agree")
        self._type_ = type_
        self._name = name
        self._value = value

    @property
    def name(self) -> str:
        return self._name

    @property
    def type_(self) -> Parameter.Type:
        return self._type_

    @property
    def value(self):
        return self._value

    def __repr__(self) -> str:
        return f"Parameter(name={self._name!r}, type_={self._type_}, value={self._value!r})"

    def get_parameter_value(self):
        parameter_value = _ParameterValue(type=self.type_.value)
        if self.type_ is not Parameter.Type.NOT_SET:
            value = self.value
            if isinstance(value, tuple):
                value = list(value)
            setattr(parameter_value, _VALUE_FIELDS[self.type_.value], value)
        return parameter_value

    def to_parameter_msg(self):
        return _ParameterMsg(name=self.name, value=self.get_parameter_value())


def get_parameter_value(string_value: str):
    """Guess a ParameterValue from a string, as ``-p name:=value`` does (YAML rules)."""
    value = _ParameterValue()
    try:
        yaml_value = yaml.safe_load(string_value)
    except yaml.YAMLError:
        yaml_value = string_value
    if isinstance(yaml_value, bool):
        value.type, value.bool_value = _ParameterType.PARAMETER_BOOL, yaml_value
    elif isinstance(yaml_value, int):
        value.type, value.integer_value = _ParameterType.PARAMETER_INTEGER, yaml_value
    elif isinstance(yaml_value, float):
        value.type, value.double_value = _ParameterType.PARAMETER_DOUBLE, yaml_value
    elif isinstance(yaml_value, list) and yaml_value:
        for kind, field in (
            (bool, "bool_array_value"),
            (int, "integer_array_value"),
            (float, "double_array_value"),
            (str, "string_array_value"),
        ):
            if all(isinstance(v, kind) for v in yaml_value) and (
                kind is bool or not any(isinstance(v, bool) for v in yaml_value)
            ):
                value.type = Parameter.Type.from_parameter_value(yaml_value).value
                setattr(value, field, yaml_value)
                break
        else:
            value.type, value.string_value = _ParameterType.PARAMETER_STRING, string_value
    elif isinstance(yaml_value, str):
        value.type, value.string_value = _ParameterType.PARAMETER_STRING, yaml_value
    else:
        value.type, value.string_value = _ParameterType.PARAMETER_STRING, string_value
    return value


def parameter_value_to_python(parameter_value):
    """The Python value of a rcl_interfaces/msg/ParameterValue (None for NOT_SET)."""
    if parameter_value.type == _ParameterType.PARAMETER_NOT_SET:
        return None
    field = _VALUE_FIELDS.get(parameter_value.type)
    if field is None:
        raise RuntimeError(f"unexpected parameter type {parameter_value.type}")
    value = getattr(parameter_value, field)
    return list(value) if field.endswith("array_value") else value


__getattr__ = module_getattr(
    "rclpy.parameter", ["parameter_dict_from_yaml_file", "AllowableParameterValue"]
)
