"""rclpy.parameter_service.ParameterService (Jazzy): the node's ``~/get_parameters`` & co."""

from __future__ import annotations

from .exceptions import ParameterNotDeclaredException
from .messages import REGISTRY, msg
from .parameter import Parameter
from .qos import qos_profile_parameters
from .unimplemented import module_getattr

__all__ = ["ParameterService"]


def _srv(name: str) -> type:
    return REGISTRY.get_service(f"rcl_interfaces/srv/{name}")


class ParameterService:
    def __init__(self, node) -> None:
        self._node = node
        for service_name, type_name, callback in (
            ("~/describe_parameters", "DescribeParameters", self._describe_parameters_callback),
            ("~/get_parameters", "GetParameters", self._get_parameters_callback),
            ("~/get_parameter_types", "GetParameterTypes", self._get_parameter_types_callback),
            ("~/list_parameters", "ListParameters", self._list_parameters_callback),
            ("~/set_parameters", "SetParameters", self._set_parameters_callback),
            (
                "~/set_parameters_atomically",
                "SetParametersAtomically",
                self._set_parameters_atomically_callback,
            ),
        ):
            node.create_service(
                _srv(type_name), service_name, callback, qos_profile=qos_profile_parameters
            )

    def _describe_parameters_callback(self, request, response):
        for name in request.names:
            try:
                descriptor = self._node.describe_parameter(name)
            except ParameterNotDeclaredException:
                response.descriptors = []
                return response
            response.descriptors.append(descriptor)
        return response

    def _get_parameters_callback(self, request, response):
        for name in request.names:
            try:
                param = self._node.get_parameter(name)
            except ParameterNotDeclaredException:
                response.values = []
                return response
            response.values.append(param.get_parameter_value())
        return response

    def _get_parameter_types_callback(self, request, response):
        types = []
        for name in request.names:
            try:
                types.append(self._node.get_parameter_type(name))
            except ParameterNotDeclaredException:
                response.types = []
                return response
        response.types = [int(getattr(t, "value", t)) for t in types]
        return response

    def _list_parameters_callback(self, request, response):
        response.result = self._node.list_parameters(list(request.prefixes), request.depth)
        return response

    def _set_parameters_callback(self, request, response):
        for p in request.parameters:
            param = Parameter.from_parameter_msg(p)
            try:
                result = self._node.set_parameters_atomically([param])
            except ParameterNotDeclaredException as e:
                result = msg("rcl_interfaces/msg/SetParametersResult")(
                    successful=False, reason=str(e)
                )
            response.results.append(result)
        return response

    def _set_parameters_atomically_callback(self, request, response):
        try:
            response.result = self._node.set_parameters_atomically(
                [Parameter.from_parameter_msg(p) for p in request.parameters]
            )
        except ParameterNotDeclaredException as e:
            response.result = msg("rcl_interfaces/msg/SetParametersResult")(
                successful=False, reason=str(e)
            )
        return response


__getattr__ = module_getattr("rclpy.parameter_service", [])
