"""The fault harness of the live tests: never installed, never part of a product package.

* :mod:`.fault_matrix`: the pipeline's nodes as processes on real rclpy, one fault at a time, and
  the audit over what they published. From the repository root::

      .venv/bin/python -m tests.live.harness.fault_matrix [--case NAME ...] [--out DIR] [--list]

* :mod:`.safety_audit`: unsafe outputs counted over recorded streams, against the filter's
  configured limits and the arm's and MoveIt Servo's published ones (no ROS).
* :mod:`.relay` and :mod:`.relay_node`: a lossy, slow link (a node, run as a process).
* :mod:`.fault_probe_node`: the matrix's probe (in the test process).
* :mod:`.cpu_hog`: one busy process per core.

The processes are started as ``python -m <this package>.<module>`` with this interpreter
(:func:`module_argv`) and an environment whose ``PYTHONPATH`` finds this package
(:func:`process_env`), whether it was imported as ``tests.live.harness`` (pytest, ``python -m``
from the repository root) or as ``harness``.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping
from pathlib import Path

__all__ = ["import_root", "module_argv", "process_env"]


def import_root() -> Path:
    """The folder from which this package imports under its current name (``__name__``)."""
    return Path(__file__).resolve().parents[__name__.count(".") + 1]


def module_argv(module: str) -> list[str]:
    """``[python, -m, <this package>.<module>]`` for a module of the harness."""
    return [sys.executable, "-m", f"{__name__}.{module}"]


def process_env(env: Mapping[str, str]) -> dict[str, str]:
    """``env`` with :func:`import_root` first on ``PYTHONPATH`` (the rest of it kept, which the
    ROS wheels' re-executed interpreter needs: pass the whole environment)."""
    out = dict(env)
    root = str(import_root())
    parts = [p for p in out.get("PYTHONPATH", "").split(os.pathsep) if p]
    out["PYTHONPATH"] = os.pathsep.join([root, *(p for p in parts if p != root)])
    return out
