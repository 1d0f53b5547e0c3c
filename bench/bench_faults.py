"""Benchmark of the pipeline under faults: the fault matrix of ``tests/live/harness``.

The same cases, in the same code, as ``tests/live/test_fault_matrix.py`` (the filter alone fed by
this process under lossy, delayed, bursty and CPU-starved inputs and simulated-clock jumps; each
of the four nodes killed and restarted in the running pipeline; the hand video ending), run as
``python -m tests.live.harness.fault_matrix --report-only`` from the repository root. Prints one
JSON object per case, each with a ``name`` (``faults.<case>``): the unsafe outputs by kind (see
``tests/live/harness/safety_audit.py``) and their total ``unsafe``, ``time_to_stop_s`` and
``time_to_recover_s`` with their bounds (null where the fault defines none), the messages the
probe saw per topic, ``problems`` (a crashed process, a traceback in a log), ``pass``; then a
``faults.summary`` line with the totals. ``--case NAME`` (repeatable) runs only those;
``--quick`` runs only :data:`QUICK_CASE` (about ten seconds).

Every figure depends on what else runs: the lines carry the 1-minute load average and the number
of cores. A case that fails is reported with ``"pass": false``; the exit status is 1 only when the
matrix could not run (a process that did not start), as for the other benchmarks. The matrix's
command line without ``--report-only`` exits 1 on any unsafe output.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
QUICK_CASE = "human_burst_1khz"  # a filter case whose fault lasts 1 s


def main(argv: list[str]) -> int:
    if "--quick" in argv:
        argv = [a for a in argv if a != "--quick"] + ["--case", QUICK_CASE]
    command = [sys.executable, "-m", "tests.live.harness.fault_matrix", "--report-only", *argv]
    return subprocess.run(command, cwd=REPO, check=False).returncode


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
