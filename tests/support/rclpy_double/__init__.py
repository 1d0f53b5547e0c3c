"""In-memory double of the rclpy Jazzy subset used by this project's nodes (test support only).

The pytest plugin (:mod:`rclpy_double.plugin`, which also documents the node-test fixtures)
calls :func:`install` when, and only when, ``import rclpy`` fails. :func:`install` puts these
modules in ``sys.modules`` under rclpy's names: ``rclpy``, ``rclpy.node``, ``rclpy.executors``,
``rclpy.parameter``, ``rclpy.parameter_service``, ``rclpy.exceptions``, ``rclpy.qos``,
``rclpy.time``, ``rclpy.duration``, ``rclpy.clock``, ``rclpy.clock_type``, ``rclpy.timer``,
``rclpy.task``, ``rclpy.context``, ``rclpy.logging``, ``rclpy.publisher``, ``rclpy.subscription``,
``rclpy.service``, ``rclpy.client``, ``rclpy.callback_groups``, ``rclpy.time_source``,
``rclpy.utilities``, ``rclpy.serialization``, plus the interface packages builtin_interfaces,
std_msgs, geometry_msgs, sensor_msgs, diagnostic_msgs, rcl_interfaces (msg and the parameter
srvs), rosgraph_msgs and std_srvs (Trigger, SetBool, Empty). Product code never imports this.

Loud failure: the other rclpy Jazzy modules (``UNIMPLEMENTED_RCLPY_MODULES``) import as stubs
whose every attribute raises ``NotImplementedError``; rclpy attributes the double lacks
(``Node.create_rate``, ``create_guard_condition``, graph queries by node, QoS event callbacks and
overriding options, ``Executor.create_task``, clock jump callbacks and sleeps, ...) raise
:class:`~rclpy_double.unimplemented.DoubleNotImplementedError` naming the piece.

Known differences from rclpy: no ``/rosout``, logger services or type-description service;
callback groups are accepted but every callback runs in the spinning thread, one at a time
(also with the MultiThreadedExecutor); nodes of different Contexts never see each other
(rclpy's would, over DDS); DDS discovery is instantaneous.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys

__all__ = ["RCLPY_MODULES", "install", "installed"]

# rclpy module name -> module of the double implementing it
RCLPY_MODULES = {
    "rclpy": "top_level",
    "rclpy.callback_groups": "callback_groups",
    "rclpy.client": "client",
    "rclpy.clock": "clock",
    "rclpy.clock_type": "clock_type",
    "rclpy.context": "context",
    "rclpy.duration": "duration",
    "rclpy.exceptions": "exceptions",
    "rclpy.executors": "executors",
    "rclpy.logging": "logging",
    "rclpy.node": "node",
    "rclpy.parameter": "parameter",
    "rclpy.parameter_service": "parameter_service",
    "rclpy.publisher": "publisher",
    "rclpy.qos": "qos",
    "rclpy.serialization": "serialization",
    "rclpy.service": "service",
    "rclpy.subscription": "subscription",
    "rclpy.task": "task",
    "rclpy.time": "time",
    "rclpy.time_source": "time_source",
    "rclpy.timer": "timer",
    "rclpy.utilities": "utilities",
}


# rclpy Jazzy modules the double does not implement: importing one gives a loud stub.
# Any other rclpy.* name stays a ModuleNotFoundError, as a typo would be with rclpy.
UNIMPLEMENTED_RCLPY_MODULES = frozenset(
    {
        "action",
        "constants",
        "destroyable",
        "endpoint_info",
        "event_handler",
        "expand_topic_name",
        "experimental",
        "guard_condition",
        "impl",
        "lifecycle",
        "logging_service",
        "parameter_client",
        "parameter_event_handler",
        "qos_event",
        "qos_overriding_options",
        "signals",
        "topic_endpoint_info",
        "topic_or_service_is_hidden",
        "type_description_service",
        "type_hash",
        "type_support",
        "validate_full_topic_name",
        "validate_namespace",
        "validate_node_name",
        "validate_parameter_name",
        "validate_topic_name",
        "wait_for_message",
        "waitable",
    }
)


class _StubFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Imports any rclpy submodule the double lacks as a loudly failing stub."""

    def find_spec(self, fullname, path=None, target=None):
        parts = fullname.split(".")
        if (
            len(parts) > 1
            and parts[0] == "rclpy"
            and parts[1] in UNIMPLEMENTED_RCLPY_MODULES
            and fullname not in sys.modules
        ):
            return importlib.machinery.ModuleSpec(fullname, self, is_package=True)
        return None

    def create_module(self, spec):
        from .unimplemented import stub_module

        return stub_module(spec.name)

    def exec_module(self, module):
        return None


_finder = _StubFinder()


def installed() -> bool:
    """True when ``rclpy`` in sys.modules is this double."""
    module = sys.modules.get("rclpy")
    return module is not None and module.__name__.startswith(__name__)


def install() -> None:
    """Put the double in place of rclpy and the interface packages (idempotent)."""
    from .messages import package_modules

    for name, module in package_modules().items():
        sys.modules.setdefault(name, module)
    top = importlib.import_module(f"{__name__}.top_level")
    top.__path__ = []  # so `import rclpy.x` is looked up as a submodule
    sys.modules["rclpy"] = top
    for rclpy_name, local in RCLPY_MODULES.items():
        module = importlib.import_module(f"{__name__}.{local}")
        sys.modules[rclpy_name] = module
        if rclpy_name != "rclpy":
            setattr(top, rclpy_name.split(".", 1)[1], module)
    if _finder not in sys.meta_path:
        sys.meta_path.append(_finder)
