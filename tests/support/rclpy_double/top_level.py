"""The ``rclpy`` package itself (Jazzy's rclpy/__init__.py): life cycle, spin and create_node."""

from __future__ import annotations

from .unimplemented import module_getattr
from .utilities import (
    get_default_context,
    get_global_executor,
    init,
    ok,
    shutdown,
    spin,
    spin_once,
    spin_until_future_complete,
    try_shutdown,
)

__all__ = [
    "create_node",
    "get_default_context",
    "get_global_executor",
    "init",
    "ok",
    "shutdown",
    "spin",
    "spin_once",
    "spin_until_future_complete",
    "try_shutdown",
]


def create_node(
    node_name: str,
    *,
    context=None,
    cli_args=None,
    namespace=None,
    use_global_arguments: bool = True,
    enable_rosout: bool = True,
    start_parameter_services: bool = True,
    parameter_overrides=None,
    allow_undeclared_parameters: bool = False,
    automatically_declare_parameters_from_overrides: bool = False,
    enable_logger_service: bool = False,
):
    from .node import Node

    return Node(
        node_name,
        context=context,
        cli_args=cli_args,
        namespace=namespace,
        use_global_arguments=use_global_arguments,
        enable_rosout=enable_rosout,
        start_parameter_services=start_parameter_services,
        parameter_overrides=parameter_overrides,
        allow_undeclared_parameters=allow_undeclared_parameters,
        automatically_declare_parameters_from_overrides=(
            automatically_declare_parameters_from_overrides
        ),
        enable_logger_service=enable_logger_service,
    )


_missing = module_getattr("rclpy", ["signals", "get_rmw_implementation_identifier"])


def __getattr__(attr: str):
    import sys

    sub = sys.modules.get(f"rclpy.{attr}")
    if sub is not None:
        return sub
    return _missing(attr)
