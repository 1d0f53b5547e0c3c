"""rclpy.exceptions (Jazzy): the same classes, constructors and messages."""

# ruff: noqa: N818  (rclpy's own exception names)

from __future__ import annotations

from .unimplemented import module_getattr

__all__ = [
    "InvalidNamespaceException",
    "InvalidNodeNameException",
    "InvalidParameterException",
    "InvalidParameterTypeException",
    "InvalidParameterValueException",
    "InvalidServiceNameException",
    "InvalidTopicNameException",
    "NameValidationException",
    "NoTypeSupportImportedException",
    "NotInitializedException",
    "ParameterAlreadyDeclaredException",
    "ParameterException",
    "ParameterImmutableException",
    "ParameterNotDeclaredException",
    "ParameterUninitializedException",
    "ROSInterruptException",
]


class NotInitializedException(Exception):
    """Raised when the rclpy implementation is accessed before rclpy.init()."""

    def __init__(self, message: str | None = None) -> None:
        if message:
            Exception.__init__(self, f"rclpy.init() has not been called. msg:{message}")
        else:
            Exception.__init__(self, "rclpy.init() has not been called.")


class NoTypeSupportImportedException(Exception):
    """Raised when there is no type support imported."""

    def __init__(self) -> None:
        Exception.__init__(self, "no type_support imported")


class NameValidationException(Exception):
    """Raised when a topic name, node name, or namespace are invalid."""

    def __init__(self, name_type: str, name: str, error_msg: str, invalid_index: int) -> None:
        indent = " " * invalid_index
        msg = f"Invalid {name_type}: {error_msg}:\n  '{name}'\n   {indent}^"
        Exception.__init__(self, msg)


class InvalidNamespaceException(NameValidationException):
    def __init__(self, name: str, error_msg: str, invalid_index: int) -> None:
        NameValidationException.__init__(self, "namespace", name, error_msg, invalid_index)


class InvalidNodeNameException(NameValidationException):
    def __init__(self, name: str, error_msg: str, invalid_index: int) -> None:
        NameValidationException.__init__(self, "node name", name, error_msg, invalid_index)


class InvalidTopicNameException(NameValidationException):
    def __init__(self, name: str, error_msg: str, invalid_index: int) -> None:
        NameValidationException.__init__(self, "topic name", name, error_msg, invalid_index)


class InvalidServiceNameException(NameValidationException):
    def __init__(self, name: str, error_msg: str, invalid_index: int) -> None:
        NameValidationException.__init__(self, "service name", name, error_msg, invalid_index)


class ParameterException(Exception):
    """Base exception for parameter-related errors."""

    def __init__(self, error_msg: str, parameters) -> None:
        Exception.__init__(self, f"{error_msg}: {parameters}")


class ParameterNotDeclaredException(ParameterException):
    def __init__(self, parameters) -> None:
        ParameterException.__init__(self, "Invalid access to undeclared parameter(s)", parameters)


class ParameterAlreadyDeclaredException(ParameterException):
    def __init__(self, parameters) -> None:
        ParameterException.__init__(self, "Parameter(s) already declared", parameters)


class InvalidParameterException(ParameterException):
    def __init__(self, parameter_name: str) -> None:
        ParameterException.__init__(self, "Invalid parameter name", parameter_name)


class InvalidParameterTypeException(ParameterException):
    def __init__(self, desired_parameter, expected_type) -> None:
        from .parameter import Parameter

        value = desired_parameter._value
        ParameterException.__init__(
            self,
            f"Trying to set parameter '{desired_parameter._name}' to '{value}'"
            f" of type '{Parameter.Type.from_parameter_value(value).name}'"
            f", expecting type '{expected_type}'",
            desired_parameter.name,
        )


class InvalidParameterValueException(ParameterException):
    def __init__(self, parameter: str, value, reason: str) -> None:
        ParameterException.__init__(
            self,
            f"Invalid parameter value ({value}) for parameter. Reason: {reason}",
            parameter,
        )


class ParameterImmutableException(ParameterException):
    def __init__(self, parameter_name: str) -> None:
        ParameterException.__init__(self, "Attempted to modify read-only parameter", parameter_name)


class ParameterUninitializedException(ParameterException):
    def __init__(self, parameter_name: str) -> None:
        ParameterException.__init__(
            self, f"The parameter '{parameter_name}' is not initialized", parameter_name
        )


class ROSInterruptException(Exception):
    def __init__(self) -> None:
        Exception.__init__(self, "rclpy.shutdown() has been called")


__getattr__ = module_getattr("rclpy.exceptions", ["InvalidHandle"])
