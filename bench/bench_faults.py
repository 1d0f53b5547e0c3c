"""Benchmark of the pipeline under faults: the fault matrix of ``we_bringup.fault_matrix``.

The same cases, in the same code, as ``tests/live/test_fault_matrix.py`` (the filter alone fed by
this process under lossy, delayed, bursty and CPU-starved inputs and simulated-clock jumps; each
of the four nodes killed and restarted in the running pipeline; the hand video ending). Prints one
JSON object per case, each with a ``name`` (``faults.<case>``): the unsafe outputs by kind
(``nonfinite``, ``over_limit``, ``over_rate``, ``stale``, ``unstopped``: see
``we_bringup.safety_audit``) and their total ``unsafe``, ``time_to_stop_s`` and
``time_to_recover_s`` with their bounds (null where the fault defines none), the messages the
probe saw per topic, ``problems`` (a crashed process, a traceback in a log), ``pass``; then a
``faults.summary`` line with the totals. ``--case NAME`` (repeatable) runs only those.

Every figure depends on what else runs: the lines carry the 1-minute load average and the number
of cores. A case that fails is reported with ``"pass": false``; the exit status is 1 only when the
matrix could not run (a process that did not start), as for the other benchmarks. The command
``we_faults`` runs the same matrix and exits 1 on any unsafe output.
"""

from __future__ import annotations

import sys

from we_bringup.fault_matrix import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:], strict=False))
