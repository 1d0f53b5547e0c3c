"""The ``main()`` of every node executable, in the Jazzy demos' shape, written once.

``rclpy.init(args=args)``, build the node, spin until Ctrl-C or an external shutdown, then
``destroy_node()`` and ``rclpy.try_shutdown()`` (``with rclpy.init()`` is rolling-only and breaks
on Jazzy). A node that refuses its start-up (a parameter of the wrong type or out of its range, a
configuration its library refuses) ends with one ``[FATAL] ... refusing to start: <reason>`` line
and exit status 1, never a traceback; malformed ``--ros-args`` end with one line on stderr and
exit status 2. An error that escapes the spin after the context was shut down (a message being
taken as the context goes down) is part of the shutdown, exit status 0; one while the context is
up is a bug and propagates.

Signals. SIGINT and SIGTERM are a request to stop, handled here in the main thread: the spin ends,
then the node is destroyed and the context shut down, in that order and by this thread alone; a
second signal during that cleanup changes nothing (no ``KeyboardInterrupt`` out of
``destroy_node``), and the exit status is 0. rclpy's own handlers are not installed
(``SignalHandlerOptions.NO``) because on Jazzy they shut the context down from rclpy's signal
thread (``trigger_guard_conditions(); shutdown_contexts()``) while this thread is already
destroying the node's entities: two threads tearing down one context, the race behind the rare
shutdown hang seen in live runs. A signal wakes the executor through Python's wakeup fd
(:func:`signal.set_wakeup_fd`), read by a small thread that ends the spin (:class:`_StopSignals`).
A cleanup that still hangs after the spin ended is cut short after :data:`CLEANUP_TIMEOUT_S`, with
the thread stacks on stderr and exit status 0 (a guard only); a cleanup stuck in a C call that
holds the GIL, where that guard's Python thread cannot run, is ended :data:`GIL_FREE_GUARD_S`
later by faulthandler's watchdog (its "Timeout" report, exit status :data:`EXIT_CLEANUP_HUNG`).
"""

from __future__ import annotations

import faulthandler
import os
import signal
import sys
import threading
from collections.abc import Callable, Sequence
from types import FrameType

import rclpy
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from we_common.parameters import RenamedParameterError

__all__ = [
    "CLEANUP_TIMEOUT_S",
    "EXIT_BAD_ARGUMENTS",
    "EXIT_CLEANUP_HUNG",
    "EXIT_REFUSED",
    "GIL_FREE_GUARD_S",
    "spin_node",
]

EXIT_REFUSED = 1
EXIT_BAD_ARGUMENTS = 2
# destroy_node() + try_shutdown() take milliseconds. A guard only (see the module docstring): the
# spin is over by then, so the node commands nothing; past this time the stacks go to stderr and
# the process exits (status 0). GIL_FREE_GUARD_S later, a guard that needs no GIL ends a cleanup
# stuck in a C call with EXIT_CLEANUP_HUNG (faulthandler's status).
CLEANUP_TIMEOUT_S = 5.0
GIL_FREE_GUARD_S = 2.0
EXIT_CLEANUP_HUNG = 1
_STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _exit_if_cleanup_hangs(name: str) -> threading.Timer:
    """Two guards, from now. At :data:`CLEANUP_TIMEOUT_S`: a timer thread says so, writes every
    thread's stack to stderr and exits with status 0 (the spin is over). A timer thread needs the
    GIL, so a cleanup stuck in a C call that holds it would outlive that guard (and the stop
    signals, ignored by design: only SIGKILL would end it); :data:`GIL_FREE_GUARD_S` later,
    faulthandler's watchdog, a C thread that needs no GIL, dumps the stacks ("Timeout") and exits
    with :data:`EXIT_CLEANUP_HUNG`."""

    def give_up() -> None:
        print(
            f"{name}: [ERROR] shutdown cleanup did not finish within {CLEANUP_TIMEOUT_S} s; "
            "thread stacks follow, then exit",
            file=sys.stderr,
            flush=True,
        )
        faulthandler.dump_traceback(file=sys.stderr, all_threads=True)
        os._exit(0)

    faulthandler.dump_traceback_later(
        CLEANUP_TIMEOUT_S + GIL_FREE_GUARD_S, exit=True, file=sys.stderr
    )
    timer = threading.Timer(CLEANUP_TIMEOUT_S, give_up)
    timer.daemon = True
    timer.start()
    return timer


class _StopSignals:
    """SIGINT and SIGTERM as a request to end the spin of the main thread (``stop`` is done).

    Python runs a signal handler only between bytecodes of the main thread, not while it waits in
    rcl; the C-level handler does write the signal number to the wakeup fd at once, so a daemon
    thread reading that fd completes ``stop`` and wakes the executor. The Python handler itself
    does nothing: no ``KeyboardInterrupt`` can land in a callback or in the cleanup.
    """

    def __init__(self, executor: SingleThreadedExecutor) -> None:
        self.stop: Future = Future()
        self._executor = executor
        self._read, self._write = os.pipe()
        os.set_blocking(self._write, False)
        self._previous = {s: signal.signal(s, self._ignore) for s in _STOP_SIGNALS}
        self._previous_fd = signal.set_wakeup_fd(self._write, warn_on_full_buffer=False)
        self._thread = threading.Thread(target=self._relay, name="stop_signals", daemon=True)
        self._thread.start()

    @staticmethod
    def _ignore(_signum: int, _frame: FrameType | None) -> None:
        pass

    def _relay(self) -> None:
        while data := os.read(self._read, 16):  # b"" once close() closed the write end
            if not self.stop.done():
                self.stop.set_result(signal.Signals(data[-1]).name)
            self._executor.wake()

    def close(self) -> None:
        """The previous handlers and wakeup fd back; the relay thread ends."""
        signal.set_wakeup_fd(self._previous_fd)
        for signum, handler in self._previous.items():
            if handler is not None:  # None: a handler not set from Python (kept as it is)
                signal.signal(signum, handler)
        os.close(self._write)
        self._thread.join(timeout=1.0)
        os.close(self._read)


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
    callback later is a bug and is not disguised as a refusal. Called from another thread than the
    main one (which alone may handle signals), rclpy's signal handlers stay in charge.
    """
    in_main = threading.current_thread() is threading.main_thread()
    try:
        rclpy.init(
            args=None if args is None else list(args),
            signal_handler_options=SignalHandlerOptions.NO if in_main else None,
        )
    except Exception as err:  # rcl's argument parser raises RCLError (not importable as such)
        print(f"{name}: cannot start: {err}", file=sys.stderr)
        return EXIT_BAD_ARGUMENTS
    node: Node | None = None
    executor = SingleThreadedExecutor()
    signals = _StopSignals(executor) if in_main else None
    try:
        try:
            node = make_node()
        except (*_PARAMETER_REFUSALS, *refused) as err:
            rclpy.logging.get_logger(name).fatal(f"refusing to start: {err}")
            return EXIT_REFUSED
        try:
            _spin(executor, node, signals)
        except Exception:
            # The context went down under a callback that was taking a message; rclpy then
            # raises from the take (e.g. "Unable to convert call argument"): a shutdown.
            if rclpy.ok():
                raise
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        watchdog = _exit_if_cleanup_hangs(name)
        executor.shutdown(timeout_sec=0.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        if signals is not None:
            signals.close()  # after the cleanup: a second signal during it changed nothing
        watchdog.cancel()
        faulthandler.cancel_dump_traceback_later()
    return 0


def _spin(executor: SingleThreadedExecutor, node: Node, signals: _StopSignals | None) -> None:
    """Spin ``node`` until the context is shut down or (``signals``) a stop signal arrives."""
    executor.add_node(node)
    if signals is None:
        while rclpy.ok():
            executor.spin_once()
        return
    while rclpy.ok() and not signals.stop.done():
        executor.spin_once_until_future_complete(signals.stop)
    if signals.stop.done():
        rclpy.logging.get_logger(node.get_name()).info(f"{signals.stop.result()}: shutting down")
