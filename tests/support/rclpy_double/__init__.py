"""In-memory double of the rclpy Jazzy subset used by this project's nodes (test support only).

The pytest plugin (:mod:`rclpy_double.plugin`) calls :func:`install` when, and only when,
``import rclpy`` fails. :func:`install` puts these modules in ``sys.modules`` under rclpy's names:
``rclpy``, ``rclpy.node``, ``rclpy.executors``, ``rclpy.parameter``, ``rclpy.exceptions``,
``rclpy.qos``, ``rclpy.time``, ``rclpy.duration``, ``rclpy.clock``, ``rclpy.clock_type``,
``rclpy.timer``, ``rclpy.task``, ``rclpy.context``, ``rclpy.logging``, ``rclpy.publisher``,
``rclpy.subscription``, ``rclpy.service``, ``rclpy.client``, ``rclpy.callback_groups``,
``rclpy.time_source``, ``rclpy.utilities``, ``rclpy.serialization``, plus the interface
packages builtin_interfaces, std_msgs, geometry_msgs, sensor_msgs, diagnostic_msgs,
rcl_interfaces, rosgraph_msgs (msg) and std_srvs (srv). Any other ``rclpy.*`` module imports
as a stub whose every attribute raises ``NotImplementedError``. Product code never imports this.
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


class _StubFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Imports any rclpy submodule the double lacks as a loudly failing stub."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname.startswith("rclpy.") and fullname not in sys.modules:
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
