"""The ``main()`` of every node executable, in the Jazzy demos' shape, written once.

``rclpy.init(args=args)``, build the node, spin until Ctrl-C or an external shutdown, then
``destroy_node()`` and ``rclpy.try_shutdown()`` (``with rclpy.init()`` is rolling-only and breaks
on Jazzy). A node that refuses its start-up (a parameter of the wrong type or out of its range, a
configuration its library refuses) ends with one ``[FATAL] ... refusing to start: <reason>`` line
and exit status 1, never a traceback; malformed ``--ros-args`` end with one line on stderr and
exit status 2. An error that escapes the spin after the context was shut down (SIGINT racing a
message being taken) is part of the shutdown, exit status 0; one while the context is up is a bug
and propagates. A cleanup that hangs after the spin ended is cut short after
:data:`CLEANUP_TIMEOUT_S`, with the thread stacks on stderr.
"""

from __future__ import annotations

import faulthandler
import os
import sys
import threading
from collections.abc import Callable, Sequence

import rclpy
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from we_common.parameters import RenamedParameterError

__all__ = ["CLEANUP_TIMEOUT_S", "EXIT_BAD_ARGUMENTS", "EXIT_REFUSED", "spin_node"]

EXIT_REFUSED = 1
EXIT_BAD_ARGUMENTS = 2
# destroy_node() + try_shutdown() take milliseconds; once in about ten live runs under load a node
# never finished them after SIGINT (cause not found yet). The spin is over by then, so the node
# commands nothing: past this time the stacks go to stderr and the process exits.
CLEANUP_TIMEOUT_S = 5.0


def _exit_if_cleanup_hangs(name: str) -> threading.Timer:
    def give_up() -> None:
        print(
            f"{name}: [ERROR] shutdown cleanup did not finish within {CLEANUP_TIMEOUT_S} s; "
            "thread stacks follow, then exit",
            file=sys.stderr,
            flush=True,
        )
        faulthandler.dump_traceback(file=sys.stderr, all_threads=True)
        os._exit(0)

    timer = threading.Timer(CLEANUP_TIMEOUT_S, give_up)
    timer.daemon = True
    timer.start()
    return timer


_PARAMETER_REFUSALS = (
    InvalidParameterTypeException,
    InvalidParameterValueException,
    RenamedParameterError,
)


def spin_node(
    make_node: Callable[[], Node],
    *,
    name: str,
    refused: tuple[type[Exception], ...] = (),
    args: Sequence[str] | None = None,
) -> int:
    """Run ``make_node()`` until shutdown; the exit status (0, or the ``EXIT_*`` codes).

    ``refused`` are the package's own start-up errors (its exception type), reported like
    rclpy's parameter refusals. They are caught only while the node is built: an error escaping a
    callback later is a bug and is not disguised as a refusal.
    """
    try:
        rclpy.init(args=None if args is None else list(args))
    except Exception as err:  # rcl's argument parser raises RCLError (not importable as such)
        print(f"{name}: cannot start: {err}", file=sys.stderr)
        return EXIT_BAD_ARGUMENTS
    node = None
    try:
        try:
            node = make_node()
        except (*_PARAMETER_REFUSALS, *refused) as err:
            rclpy.logging.get_logger(name).fatal(f"refusing to start: {err}")
            return EXIT_REFUSED
        try:
            rclpy.spin(node)
        except Exception:
            # A SIGINT shuts the context down under a callback that is taking a message; rclpy
            # then raises from the take (e.g. "Unable to convert call argument"): a shutdown.
            if rclpy.ok():
                raise
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        watchdog = _exit_if_cleanup_hangs(name)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        watchdog.cancel()
    return 0
