"""rclpy.node.Node (Jazzy) on the in-memory graph of its Context.

Parameter handling follows rclpy's node.py line by line: overrides win over defaults, a
statically typed parameter refuses another type (a DOUBLE refuses an int), descriptors'
ranges accept their endpoints (floats with relative tolerance 1e-6) and honour ``step``,
``read_only`` refuses every set, and the first refusing on-set callback wins with nothing set.
"""

from __future__ import annotations

import math
import warnings
import weakref
from collections.abc import Callable
from typing import Any

from .callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from .client import Client
from .clock import ROSClock
from .exceptions import (
    InvalidParameterTypeException,
    InvalidParameterValueException,
    NotInitializedException,
    ParameterAlreadyDeclaredException,
    ParameterImmutableException,
    ParameterNotDeclaredException,
    ParameterUninitializedException,
)
from .logging import get_logger
from .messages import is_message_class, is_service_class, msg
from .names import (
    expand_topic_name,
    normalize_namespace,
    validate_node_name,
    validate_topic_name,
)
from .parameter import PARAMETER_SEPARATOR_STRING, Parameter
from .publisher import Publisher
from .qos import QoSProfile, qos_profile_parameter_events, qos_profile_services_default
from .service import Service
from .subscription import Subscription
from .time_source import TimeSource
from .timer import Timer
from .unimplemented import mark_unimplemented, module_getattr

__all__ = ["Node"]

_ParameterDescriptor = msg("rcl_interfaces/msg/ParameterDescriptor")
_ParameterEvent = msg("rcl_interfaces/msg/ParameterEvent")
_ParameterType = msg("rcl_interfaces/msg/ParameterType")
_ParameterValue = msg("rcl_interfaces/msg/ParameterValue")
_SetParametersResult = msg("rcl_interfaces/msg/SetParametersResult")

_S_TO_NS = 1000 * 1000 * 1000


def _validate_parameter_name(name: str) -> None:
    from .exceptions import InvalidParameterException

    if not name or name.startswith(".") or name.endswith("."):
        raise InvalidParameterException(name)


def _check_msg_type(msg_type) -> None:
    if not is_message_class(msg_type):
        raise TypeError(f"{msg_type!r} is not a message type of the rclpy double")


class Node:
    """A Node in the (in-memory) ROS graph."""

    PARAM_REL_TOL = 1e-6

    def __init__(
        self,
        node_name: str,
        *,
        context=None,
        cli_args: list[str] | None = None,
        namespace: str | None = None,
        use_global_arguments: bool = True,
        enable_rosout: bool = True,
        start_parameter_services: bool = True,
        parameter_overrides: list[Parameter] | None = None,
        allow_undeclared_parameters: bool = False,
        automatically_declare_parameters_from_overrides: bool = False,
        enable_logger_service: bool = False,
    ) -> None:
        from .names import parse_ros_args
        from .utilities import get_default_context

        self._context = get_default_context() if context is None else context
        self._parameters: dict[str, Parameter] = {}
        self._descriptors: dict[str, Any] = {}
        self._publishers: list[Publisher] = []
        self._subscriptions: list[Subscription] = []
        self._clients: list[Client] = []
        self._services: list[Service] = []
        self._timers: list[Timer] = []
        self._default_callback_group = MutuallyExclusiveCallbackGroup()
        self._rate_group = ReentrantCallbackGroup()
        self._pre_set_parameters_callbacks: list[Callable] = []
        self._on_set_parameters_callbacks: list[Callable] = []
        self._post_set_parameters_callbacks: list[Callable] = []
        self._allow_undeclared_parameters = allow_undeclared_parameters
        self._executor_weakref = None
        self._destroyed = False

        if not self._context.ok():
            raise NotInitializedException("cannot create node")

        ros_args = parse_ros_args(None)
        if use_global_arguments:
            ros_args.extend(self._context._ros_args)
        ros_args.extend(parse_ros_args(cli_args))
        validate_node_name(node_name)
        node_name = ros_args.node_name.get(node_name, ros_args.node_name.get(None, node_name))
        validate_node_name(node_name)
        namespace = ros_args.namespace.get(node_name, ros_args.namespace.get(None, namespace or ""))
        self._name = node_name
        self._namespace = normalize_namespace(namespace)
        self._remaps = [
            (lhs, rhs) for target, lhs, rhs in ros_args.remaps if target in (None, node_name)
        ]
        self._logger = get_logger(self._logger_name())
        self._context._graph.nodes.append(self)

        self._parameter_event_publisher = self.create_publisher(
            _ParameterEvent, "/parameter_events", qos_profile_parameter_events
        )
        self._parameter_overrides: dict[str, Parameter] = {}
        for target, name, value in ros_args.parameters:
            if target in (None, node_name):
                self._parameter_overrides[name] = Parameter(name, value=value)
        if parameter_overrides is not None:
            self._parameter_overrides.update({p.name: p for p in parameter_overrides})

        self._clock = ROSClock()

        if automatically_declare_parameters_from_overrides:
            self.declare_parameters(
                "",
                [
                    (name, param.value, _ParameterDescriptor())
                    for name, param in self._parameter_overrides.items()
                ],
                ignore_override=True,
            )

        self._time_source = TimeSource(node=self)
        self._time_source.attach_clock(self._clock)

        if start_parameter_services:
            from .parameter_service import ParameterService

            self._parameter_service = ParameterService(self)

        # rclpy's TypeDescriptionService declares this parameter on every node; the double
        # declares it the same way but never starts ~/get_type_description.
        if not self.has_parameter("start_type_description_service"):
            self.declare_parameter(
                "start_type_description_service",
                True,
                _ParameterDescriptor(
                    type=_ParameterType.PARAMETER_BOOL,
                    description="If enabled, start the ~/get_type_description service.",
                    read_only=True,
                ),
            )

    def _logger_name(self) -> str:
        parts = [p for p in self._namespace.split("/") if p] + [self._name]
        return ".".join(parts)

    # -- identity ----------------------------------------------------------------------------
    @property
    def context(self):
        return self._context

    @property
    def default_callback_group(self):
        return self._default_callback_group

    @property
    def publishers(self):
        yield from self._publishers

    @property
    def subscriptions(self):
        yield from self._subscriptions

    @property
    def clients(self):
        yield from self._clients

    @property
    def services(self):
        yield from self._services

    @property
    def timers(self):
        yield from self._timers

    @property
    def executor(self):
        return self._executor_weakref() if self._executor_weakref else None

    @executor.setter
    def executor(self, new_executor) -> None:
        current = self.executor
        if current == new_executor:
            return
        if current is not None:
            current.remove_node(self)
        if new_executor is None:
            self._executor_weakref = None
        else:
            new_executor.add_node(self)
            self._executor_weakref = weakref.ref(new_executor)

    def _wake_executor(self) -> None:
        self._context._graph.wake()

    def get_name(self) -> str:
        return self._name

    def get_namespace(self) -> str:
        return self._namespace

    def get_fully_qualified_name(self) -> str:
        return ("" if self._namespace == "/" else self._namespace) + "/" + self._name

    def get_clock(self):
        return self._clock

    def get_logger(self):
        return self._logger

    # -- names -------------------------------------------------------------------------------
    def _resolve(self, name: str, *, is_service: bool, only_expand: bool) -> str:
        validate_topic_name(name, is_service=is_service)
        expanded = expand_topic_name(name, self._name, self._namespace)
        if only_expand:
            return expanded
        for lhs, rhs in self._remaps:
            if expand_topic_name(lhs, self._name, self._namespace) == expanded:
                return expand_topic_name(rhs, self._name, self._namespace)
        return expanded

    def resolve_topic_name(self, topic: str, *, only_expand: bool = False) -> str:
        return self._resolve(topic, is_service=False, only_expand=only_expand)

    def resolve_service_name(self, service: str, *, only_expand: bool = False) -> str:
        return self._resolve(service, is_service=True, only_expand=only_expand)

    # -- parameters --------------------------------------------------------------------------
    def declare_parameter(
        self, name: str, value: Any = None, descriptor=None, ignore_override: bool = False
    ) -> Parameter:
        if value is None and descriptor is None:
            args: tuple = (name,)
        else:
            descriptor = _ParameterDescriptor() if descriptor is None else descriptor
            args = (name, value, descriptor)
        return self.declare_parameters("", [args], ignore_override)[0]

    def declare_parameters(
        self, namespace: str, parameters: list[tuple], ignore_override: bool = False
    ) -> list[Parameter]:
        parameter_list: list[Parameter] = []
        descriptors: dict[str, Any] = {}
        for index, parameter_tuple in enumerate(parameters):
            if len(parameter_tuple) < 1 or len(parameter_tuple) > 3:
                raise TypeError(
                    f"Invalid parameter tuple length at index {index} in parameters list: "
                    f"{parameter_tuple}; expecting length between 1 and 3"
                )
            value = None
            name = parameter_tuple[0]
            if not isinstance(name, str):
                raise TypeError(
                    f"First element {name} at index {index} in parameters list is not a str."
                )
            if namespace:
                name = f"{namespace}.{name}"
            _validate_parameter_name(name)
            second_arg = parameter_tuple[1] if len(parameter_tuple) > 1 else None
            descriptor = parameter_tuple[2] if len(parameter_tuple) > 2 else _ParameterDescriptor()
            if not isinstance(descriptor, _ParameterDescriptor):
                raise TypeError(
                    f"Third element {descriptor} at index {index} in parameters list "
                    "is not a ParameterDescriptor."
                )
            if len(parameter_tuple) == 1:
                warnings.warn(
                    f"when declaring parameter named '{name}', declaring a parameter only "
                    "providing its name is deprecated. You have to either:\n"
                    '\t- Pass a name and a default value different to "PARAMETER NOT SET"'
                    " (and optionally a descriptor).\n"
                    "\t- Pass a name and a parameter type.\n"
                    "\t- Pass a name and a descriptor with `dynamic_typing=True",
                    stacklevel=3,
                )
                descriptor.dynamic_typing = True
            if isinstance(second_arg, Parameter.Type):
                if second_arg == Parameter.Type.NOT_SET:
                    raise ValueError(
                        f"Cannot declare parameter {{{name}}} as statically typed of type NOT_SET"
                    )
                if descriptor.dynamic_typing is True:
                    raise ValueError(
                        f"When declaring parameter {{{name}}} passing a descriptor with"
                        "`dynamic_typing=True` is not allowed when the parameter type is provided"
                    )
                descriptor.type = second_arg.value
            else:
                value = second_arg
                if not descriptor.dynamic_typing:
                    if isinstance(value, _ParameterValue):
                        descriptor.type = value.type
                    else:
                        descriptor.type = Parameter.Type.from_parameter_value(value).value
                    if descriptor.type == _ParameterType.PARAMETER_NOT_SET:
                        raise ValueError(
                            "Cannot declare a statically typed parameter with default value "
                            "of type PARAMETER_NOT_SET"
                        )
            if not ignore_override and name in self._parameter_overrides:
                value = self._parameter_overrides[name].value
            parameter_list.append(Parameter(name, value=value))
            descriptors[name] = descriptor

        already = [p.name for p in parameter_list if p.name in self._parameters]
        if any(already):
            raise ParameterAlreadyDeclaredException(already)
        self._declare_parameter_common(parameter_list, descriptors)
        return [self._parameters[p.name] for p in parameter_list]

    def _declare_parameter_common(self, parameter_list, descriptors) -> list:
        results = []
        for param in parameter_list:
            result = self._set_parameters_atomically_common(
                [param], descriptors, allow_not_set_type=True
            )
            if not result.successful:
                if result.reason.startswith("Wrong parameter type"):
                    raise InvalidParameterTypeException(
                        param, Parameter.Type(descriptors[param._name].type).name
                    )
                raise InvalidParameterValueException(param.name, param.value, result.reason)
            results.append(result)
        return results

    def undeclare_parameter(self, name: str) -> None:
        if not self.has_parameter(name):
            raise ParameterNotDeclaredException(name)
        if self._descriptors[name].read_only:
            raise ParameterImmutableException(name)
        del self._parameters[name]
        del self._descriptors[name]

    def has_parameter(self, name: str) -> bool:
        return name in self._parameters

    def get_parameter_types(self, names: list[str]) -> list:
        if not all(isinstance(n, str) for n in names):
            raise TypeError("All names must be instances of type str")
        return [self.get_parameter_type(n) for n in names]

    def get_parameter_type(self, name: str):
        if self.has_parameter(name):
            return self._parameters[name].type_.value
        if self._allow_undeclared_parameters:
            return Parameter.Type.NOT_SET
        raise ParameterNotDeclaredException(name)

    def get_parameters(self, names: list[str]) -> list[Parameter]:
        if not all(isinstance(n, str) for n in names):
            raise TypeError("All names must be instances of type str")
        return [self.get_parameter(n) for n in names]

    def get_parameter(self, name: str) -> Parameter:
        if self.has_parameter(name):
            parameter = self._parameters[name]
            if parameter.type_ != Parameter.Type.NOT_SET or self._descriptors[name].dynamic_typing:
                return parameter
            raise ParameterUninitializedException(name)
        if self._allow_undeclared_parameters:
            return Parameter(name, Parameter.Type.NOT_SET, None)
        raise ParameterNotDeclaredException(name)

    def get_parameter_or(self, name: str, alternative_value: Parameter | None = None):
        if alternative_value is None:
            alternative_value = Parameter(name, Parameter.Type.NOT_SET)
        if not self.has_parameter(name):
            return alternative_value
        if self._parameters[name].type_ == Parameter.Type.NOT_SET:
            return alternative_value
        return self._parameters[name]

    def get_parameters_by_prefix(self, prefix: str) -> dict[str, Parameter]:
        if prefix:
            prefix = prefix + PARAMETER_SEPARATOR_STRING
        return {
            name[len(prefix) :]: value
            for name, value in self._parameters.items()
            if name.startswith(prefix)
        }

    def set_parameters(self, parameter_list: list[Parameter]) -> list:
        return [self._set_parameters_atomically([param]) for param in parameter_list]

    def set_parameters_atomically(self, parameter_list: list[Parameter]):
        return self._set_parameters_atomically(parameter_list)

    def _set_parameters_atomically(self, parameter_list: list[Parameter]):
        modified = self._call_pre_set_parameters_callback(parameter_list)
        if modified is not None:
            parameter_list = modified
            if len(parameter_list) == 0:
                return _SetParametersResult(
                    successful=False,
                    reason="parameter list cannot be empty, this might be due to "
                    "pre_set_parameters_callback modifying the original parameters list.",
                )
        self._check_undeclared_parameters(parameter_list)
        return self._set_parameters_atomically_common(parameter_list)

    def _set_parameters_atomically_common(
        self, parameter_list, descriptors=None, allow_not_set_type: bool = False
    ):
        if descriptors is not None:
            result = self._apply_descriptors(parameter_list, descriptors, False)
        else:
            result = self._apply_descriptors(parameter_list, self._descriptors, True)
        if not result.successful:
            return result
        for callback in self._on_set_parameters_callbacks:
            result = callback(parameter_list)
            if not result.successful:
                return result
        result = _SetParametersResult(successful=True)

        event = _ParameterEvent()
        event.node = self.get_fully_qualified_name()
        for param in parameter_list:
            if not allow_not_set_type and param.type_ == Parameter.Type.NOT_SET:
                event.deleted_parameters.append(param.to_parameter_msg())
                self._parameters.pop(param.name, None)
                self._descriptors.pop(param.name, None)
            else:
                if descriptors is not None:
                    self._descriptors[param.name] = descriptors[param.name]
                elif param.name not in self._descriptors:
                    descriptor = _ParameterDescriptor()
                    descriptor.dynamic_typing = True
                    self._descriptors[param.name] = descriptor
                if self.get_parameter_or(param.name).type_ == Parameter.Type.NOT_SET:
                    event.new_parameters.append(param.to_parameter_msg())
                else:
                    event.changed_parameters.append(param.to_parameter_msg())
                self._parameters[param.name] = param
        event.stamp = self._clock.now().to_msg()
        if self._parameter_event_publisher is not None:
            self._parameter_event_publisher.publish(event)
        self._call_post_set_parameters_callback(parameter_list)
        return result

    def _check_undeclared_parameters(self, parameter_list) -> None:
        if not all(isinstance(p, Parameter) for p in parameter_list):
            raise TypeError(f"parameter must be instance of type '{Parameter!r}'")
        undeclared = [p.name for p in parameter_list if p.name not in self._parameters]
        if not self._allow_undeclared_parameters and undeclared:
            raise ParameterNotDeclaredException(undeclared)

    def _call_pre_set_parameters_callback(self, parameter_list):
        if not self._pre_set_parameters_callbacks:
            return None
        modified: list[Parameter] = []
        for callback in self._pre_set_parameters_callbacks:
            modified.extend(callback(parameter_list))
        return modified

    def _call_post_set_parameters_callback(self, parameter_list) -> None:
        for callback in self._post_set_parameters_callbacks:
            callback(parameter_list)

    def add_pre_set_parameters_callback(self, callback) -> None:
        self._pre_set_parameters_callbacks.insert(0, callback)

    def add_on_set_parameters_callback(self, callback) -> None:
        self._on_set_parameters_callbacks.insert(0, callback)

    def add_post_set_parameters_callback(self, callback) -> None:
        self._post_set_parameters_callbacks.insert(0, callback)

    def remove_pre_set_parameters_callback(self, callback) -> None:
        self._pre_set_parameters_callbacks.remove(callback)

    def remove_on_set_parameters_callback(self, callback) -> None:
        self._on_set_parameters_callbacks.remove(callback)

    def remove_post_set_parameters_callback(self, callback) -> None:
        self._post_set_parameters_callbacks.remove(callback)

    def _apply_descriptors(self, parameter_list, descriptors, check_read_only: bool = True):
        for param in parameter_list:
            if param.name in descriptors:
                result = self._apply_descriptor(param, descriptors[param.name], check_read_only)
                if not result.successful:
                    return result
        return _SetParametersResult(successful=True)

    def _apply_descriptor(self, parameter, descriptor=None, check_read_only: bool = True):
        if descriptor is None:
            descriptor = self.describe_parameter(parameter.name)
        else:
            descriptor.name = parameter.name
        if check_read_only and descriptor.read_only:
            return _SetParametersResult(
                successful=False,
                reason=f"Trying to set a read-only parameter: {parameter.name}.",
            )
        if descriptor.dynamic_typing:
            descriptor.type = parameter.type_.value
        elif self.has_parameter(parameter.name) and parameter.type_ == Parameter.Type.NOT_SET:
            return _SetParametersResult(
                successful=False, reason="Static parameter cannot be undeclared"
            )
        elif parameter.type_ != Parameter.Type.NOT_SET and parameter.type_.value != descriptor.type:
            return _SetParametersResult(
                successful=False,
                reason=(
                    "Wrong parameter type, expected "
                    f"'{Parameter.Type(descriptor.type)}' got '{parameter.type_}'"
                ),
            )
        if parameter.type_ == Parameter.Type.INTEGER and descriptor.integer_range:
            return self._apply_integer_range(parameter, descriptor.integer_range[0])
        if parameter.type_ == Parameter.Type.DOUBLE and descriptor.floating_point_range:
            return self._apply_floating_point_range(parameter, descriptor.floating_point_range[0])
        return _SetParametersResult(successful=True)

    def _apply_integer_range(self, parameter, integer_range):
        min_value = min(integer_range.from_value, integer_range.to_value)
        max_value = max(integer_range.from_value, integer_range.to_value)
        if parameter.value in (min_value, max_value):
            return _SetParametersResult(successful=True)
        if not min_value < parameter.value < max_value:
            return _SetParametersResult(
                successful=False,
                reason=f"Parameter {parameter.name} out of range. "
                f"Min: {min_value}, Max: {max_value}, value: {parameter.value}",
            )
        if integer_range.step != 0 and (parameter.value - min_value) % integer_range.step != 0:
            return _SetParametersResult(
                successful=False,
                reason=f"The parameter value for {parameter.name} is not a valid step. "
                f"Min: {min_value}, max: {max_value}, value: {parameter.value}, "
                f"step: {integer_range.step}",
            )
        return _SetParametersResult(successful=True)

    def _apply_floating_point_range(self, parameter, floating_point_range):
        min_value = min(floating_point_range.from_value, floating_point_range.to_value)
        max_value = max(floating_point_range.from_value, floating_point_range.to_value)
        if math.isclose(parameter.value, min_value, rel_tol=self.PARAM_REL_TOL) or math.isclose(
            parameter.value, max_value, rel_tol=self.PARAM_REL_TOL
        ):
            return _SetParametersResult(successful=True)
        if not min_value < parameter.value < max_value:
            return _SetParametersResult(
                successful=False,
                reason=f"Parameter {parameter.name} out of range "
                f"Min: {min_value}, Max: {max_value}, value: {parameter.value}",
            )
        step = floating_point_range.step
        if step != 0.0:
            distance_int_steps = round((parameter.value - min_value) / step)
            if not math.isclose(
                min_value + distance_int_steps * step, parameter.value, rel_tol=self.PARAM_REL_TOL
            ):
                return _SetParametersResult(
                    successful=False,
                    reason=f"The parameter value for {parameter.name} is not close enough to a "
                    f"valid step. Min: {min_value}, max: {max_value}, value: {parameter.value}, "
                    f"step: {step}",
                )
        return _SetParametersResult(successful=True)

    def list_parameters(self, prefixes: list[str], depth: int):
        if not isinstance(prefixes, list):
            raise TypeError("The prefixes argument must be a list")
        if not all(isinstance(prefix, str) for prefix in prefixes):
            raise TypeError("All prefixes must be instances of type str")
        if not isinstance(depth, int):
            raise TypeError("The depth must be instance of type int")
        if depth < 0:
            raise ValueError("The depth must be greater than or equal to zero")
        result = msg("rcl_interfaces/msg/ListParametersResult")()
        sep = PARAMETER_SEPARATOR_STRING
        recursive_depth = 0  # ListParameters.Request.DEPTH_RECURSIVE

        def shallow(name: str) -> bool:
            return name.count(sep) < depth

        recursive = not prefixes and depth == recursive_depth
        for name in self._parameters:
            if not recursive:
                get_all = not prefixes and shallow(name)
                if not get_all and not any(
                    name == prefix
                    or (
                        name.startswith(prefix + sep)
                        and (depth == recursive_depth or shallow(name[len(prefix) + 1 :]))
                    )
                    for prefix in prefixes
                ):
                    continue
            result.names.append(name)
            last = name.rfind(sep)
            if last != -1 and name[:last] not in result.prefixes:
                result.prefixes.append(name[:last])
        return result

    def describe_parameter(self, name: str):
        try:
            return self._descriptors[name]
        except KeyError:
            if self._allow_undeclared_parameters:
                return _ParameterDescriptor()
            raise ParameterNotDeclaredException(name) from None

    def describe_parameters(self, names: list[str]) -> list:
        return [self.describe_parameter(n) for n in names]

    # -- entities ----------------------------------------------------------------------------
    def _validate_qos_or_depth_parameter(self, qos_or_depth) -> QoSProfile:
        if isinstance(qos_or_depth, QoSProfile):
            return qos_or_depth
        if isinstance(qos_or_depth, int):
            if qos_or_depth < 0:
                raise ValueError("history depth must be greater than or equal to zero")
            return QoSProfile(depth=qos_or_depth)
        raise TypeError(f"Expected QoSProfile or int, but received {type(qos_or_depth)!r}")

    def _check_alive(self) -> None:
        if self._destroyed:
            raise RuntimeError(f"node '{self._name}' has been destroyed")

    def create_publisher(
        self,
        msg_type,
        topic: str,
        qos_profile,
        *,
        callback_group=None,
        event_callbacks=None,
        qos_overriding_options=None,
        publisher_class=Publisher,
    ) -> Publisher:
        self._check_alive()
        qos_profile = self._validate_qos_or_depth_parameter(qos_profile)
        _check_msg_type(msg_type)
        if qos_overriding_options is not None or event_callbacks is not None:
            _refuse("create_publisher(qos_overriding_options=/event_callbacks=)")
        publisher = publisher_class(
            self,
            msg_type,
            topic,
            qos_profile,
            callback_group=callback_group or self.default_callback_group,
        )
        self._publishers.append(publisher)
        self._wake_executor()
        return publisher

    def create_subscription(
        self,
        msg_type,
        topic: str,
        callback: Callable,
        qos_profile,
        *,
        callback_group=None,
        event_callbacks=None,
        qos_overriding_options=None,
        raw: bool = False,
    ) -> Subscription:
        self._check_alive()
        qos_profile = self._validate_qos_or_depth_parameter(qos_profile)
        _check_msg_type(msg_type)
        if qos_overriding_options is not None or event_callbacks is not None:
            _refuse("create_subscription(qos_overriding_options=/event_callbacks=)")
        callback_group = callback_group or self.default_callback_group
        subscription = Subscription(
            self, msg_type, topic, callback, callback_group, qos_profile, raw
        )
        callback_group.add_entity(subscription)
        self._subscriptions.append(subscription)
        self._wake_executor()
        return subscription

    def create_client(
        self,
        srv_type,
        srv_name: str,
        *,
        qos_profile: QoSProfile = qos_profile_services_default,
        callback_group=None,
    ) -> Client:
        self._check_alive()
        if not is_service_class(srv_type):
            raise TypeError(f"{srv_type!r} is not a service type of the rclpy double")
        callback_group = callback_group or self.default_callback_group
        client = Client(self, srv_type, srv_name, qos_profile, callback_group)
        callback_group.add_entity(client)
        self._clients.append(client)
        self._wake_executor()
        return client

    def create_service(
        self,
        srv_type,
        srv_name: str,
        callback: Callable,
        *,
        qos_profile: QoSProfile = qos_profile_services_default,
        callback_group=None,
    ) -> Service:
        self._check_alive()
        if not is_service_class(srv_type):
            raise TypeError(f"{srv_type!r} is not a service type of the rclpy double")
        callback_group = callback_group or self.default_callback_group
        service = Service(self, srv_type, srv_name, callback, callback_group, qos_profile)
        callback_group.add_entity(service)
        self._services.append(service)
        self._wake_executor()
        return service

    def create_timer(
        self,
        timer_period_sec: float,
        callback: Callable,
        callback_group=None,
        clock=None,
        autostart: bool = True,
    ) -> Timer:
        self._check_alive()
        timer_period_nsec = int(float(timer_period_sec) * _S_TO_NS)
        if callback_group is None:
            callback_group = self.default_callback_group
        if clock is None:
            clock = self._clock
        timer = Timer(
            callback,
            callback_group,
            timer_period_nsec,
            clock,
            context=self.context,
            autostart=autostart,
        )
        callback_group.add_entity(timer)
        self._timers.append(timer)
        self._wake_executor()
        return timer

    def _destroy(self, entities: list, entity) -> bool:
        if entity in entities:
            entities.remove(entity)
            entity.destroy()
            self._wake_executor()
            return True
        return False

    def destroy_publisher(self, publisher: Publisher) -> bool:
        return self._destroy(self._publishers, publisher)

    def destroy_subscription(self, subscription: Subscription) -> bool:
        return self._destroy(self._subscriptions, subscription)

    def destroy_client(self, client: Client) -> bool:
        return self._destroy(self._clients, client)

    def destroy_service(self, service: Service) -> bool:
        return self._destroy(self._services, service)

    def destroy_timer(self, timer: Timer) -> bool:
        return self._destroy(self._timers, timer)

    def destroy_node(self) -> None:
        self._parameter_event_publisher = None
        for entities in (
            self._publishers,
            self._subscriptions,
            self._clients,
            self._services,
            self._timers,
        ):
            while entities:
                self._destroy(entities, entities[0])
        self._time_source._clock_sub = None
        graph = self._context._graph
        with graph.lock:
            if self in graph.nodes:
                graph.nodes.remove(self)
        self._destroyed = True
        self._wake_executor()

    # -- graph queries -----------------------------------------------------------------------
    def count_publishers(self, topic_name: str) -> int:
        graph = self._context._graph
        return graph.count(graph.publishers, self.resolve_topic_name(topic_name))

    def count_subscribers(self, topic_name: str) -> int:
        graph = self._context._graph
        return graph.count(graph.subscriptions, self.resolve_topic_name(topic_name))

    def count_services(self, service_name: str) -> int:
        graph = self._context._graph
        return graph.count(graph.services, self.resolve_service_name(service_name))

    def count_clients(self, service_name: str) -> int:
        graph = self._context._graph
        return graph.count(graph.clients, self.resolve_service_name(service_name))

    def get_topic_names_and_types(self, no_demangle: bool = False):
        return self._context._graph.topic_names_and_types()

    def get_node_names(self) -> list[str]:
        return [n.get_name() for n in list(self._context._graph.nodes)]

    def get_node_names_and_namespaces(self) -> list[tuple[str, str]]:
        return [(n.get_name(), n.get_namespace()) for n in list(self._context._graph.nodes)]

    def __repr__(self) -> str:
        return f"<rclpy_double Node {self.get_fully_qualified_name()}>"


def _refuse(what: str):
    from .unimplemented import DoubleNotImplementedError

    raise DoubleNotImplementedError(f"rclpy.node.Node.{what}")


mark_unimplemented(
    Node,
    [
        "handle",
        "waitables",
        "guards",
        "add_waitable",
        "remove_waitable",
        "create_guard_condition",
        "destroy_guard_condition",
        "create_rate",
        "destroy_rate",
        "set_descriptor",
        "get_service_names_and_types",
        "get_publisher_names_and_types_by_node",
        "get_subscriber_names_and_types_by_node",
        "get_service_names_and_types_by_node",
        "get_client_names_and_types_by_node",
        "get_node_names_and_namespaces_with_enclaves",
        "get_fully_qualified_node_names",
        "get_publishers_info_by_topic",
        "get_subscriptions_info_by_topic",
        "wait_for_node",
    ],
    owner="rclpy.node.Node",
)

__getattr__ = module_getattr("rclpy.node", ["HIDDEN_NODE_PREFIX", "NodeNameNonExistentError"])
