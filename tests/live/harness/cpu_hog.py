"""A bounded CPU hog for fault injection: one busy process per core, for a given time.

Usage::

    python -m tests.live.harness.cpu_hog SECONDS [--processes N]

Starts ``N`` (default: the number of cores) processes that each spin in a pure-Python loop for
``SECONDS`` (at most :data:`MAX_SECONDS`) and then exit; the parent waits for them and exits 0.
A SIGINT or SIGTERM ends the children early (they are this process's own, started with
``multiprocessing``, and get the signal through :meth:`multiprocessing.Process.terminate`).
Nothing is allocated, written or sent: it only takes CPU time from whatever else runs.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import signal
import sys
import time
from collections.abc import Sequence

__all__ = ["MAX_SECONDS", "busy", "main"]

MAX_SECONDS = 60.0


def busy(seconds: float) -> int:
    """Spin for ``seconds`` of wall time; the number of loop rounds (so the work is not idle)."""
    deadline = time.monotonic() + seconds
    rounds = 0
    while time.monotonic() < deadline:
        for _ in range(1000):
            rounds += 1
    return rounds


def _child(seconds: float) -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    busy(seconds)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m tests.live.harness.cpu_hog",
        description="Keep every core busy for SECONDS (one busy process per core), then exit.",
    )
    parser.add_argument("seconds", type=float, help=f"how long, at most {MAX_SECONDS:g} s")
    parser.add_argument(
        "--processes", type=int, default=os.cpu_count() or 1, help="busy processes (default: cores)"
    )
    args = parser.parse_args(argv)
    if not 0.0 < args.seconds <= MAX_SECONDS:
        parser.error(f"seconds must be in (0, {MAX_SECONDS:g}], got {args.seconds}")
    if args.processes < 1:
        parser.error(f"--processes must be at least 1, got {args.processes}")
    children = [
        multiprocessing.Process(target=_child, args=(args.seconds,), daemon=True)
        for _ in range(args.processes)
    ]

    def stop(_signum: int, _frame: object) -> None:
        for child in children:
            if child.is_alive():
                child.terminate()

    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    for child in children:
        child.start()
    for child in children:
        child.join(timeout=args.seconds + 10.0)
    print(f"cpu_hog: {args.processes} busy processes for {args.seconds:g} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
