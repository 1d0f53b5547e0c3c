"""The cleanup guard of ``spin_node`` ends a process whose cleanup hangs, even in a C call that
holds the GIL (where a Python timer thread cannot run and the stop signals are ignored)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

from we_common.dds import isolate
from we_common.node_main import CLEANUP_TIMEOUT_S, EXIT_CLEANUP_HUNG, GIL_FREE_GUARD_S

# destroy_node blocks in libc's sleep() called through ctypes.PyDLL, which keeps the GIL: the shape
# of a cleanup stuck inside rcl, seen once in a live run (the node logged "SIGINT: shutting down"
# and needed SIGKILL 20 s later).
STUCK_NODE = """
import ctypes, sys
from rclpy.node import Node
from we_common.node_main import spin_node

class Stuck(Node):
    def __init__(self):
        super().__init__("stuck")
        self.create_timer(0.05, lambda: None)
        print("up", flush=True)

    def destroy_node(self):
        ctypes.PyDLL(None).sleep(60)
        return super().destroy_node()

sys.exit(spin_node(Stuck, name="stuck", args=sys.argv))
"""
# start-up and the dump on a loaded machine; the hang itself is 60 s
BOUND_S = CLEANUP_TIMEOUT_S + GIL_FREE_GUARD_S + 15.0


def test_a_cleanup_stuck_holding_the_gil_ends_after_the_timeout_with_the_stacks():
    env = dict(os.environ)
    isolate(env)
    proc = subprocess.Popen(
        [sys.executable, "-c", STUCK_NODE],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        assert proc.stdout.readline().strip() == "up"
        time.sleep(0.3)
        start = time.monotonic()
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=BOUND_S)
        took = time.monotonic() - start
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == EXIT_CLEANUP_HUNG, err[-2000:]
    assert took >= CLEANUP_TIMEOUT_S + GIL_FREE_GUARD_S - 0.5  # the GIL-free guard ended it
    assert "Timeout" in err, err[-2000:]
    assert "destroy_node" in err, err[-2000:]  # the stuck frame is named
