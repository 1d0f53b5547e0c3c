"""Benchmark of one WE-Filter step (closed form) against a literal numeric solution of Eq. 6.

Prints one JSON object per line, each with a ``name``:

* ``filter_step.departure`` (every DOF rejected, Eq. 6 solved 7 times: the goal workload) and
  ``filter_step.stream`` (a random-walk mix, about 38% rejected): median and 90th percentile of
  one 7-DOF ``WEFilter.step`` (µs), goal median <= 15 µs (issue 18: "the core step is back at or
  below 15 µs"), with the 1-minute load average beside it (the machine may be shared);
* ``filter_step.scipy_reference``: the same steps solved literally: Eq. 5 per DOF, then Eq. 6 by
  ``scipy.optimize.minimize_scalar(method="bounded")`` maximising ``W_c`` per rejected DOF over
  the interval the constraints allow (between h and r, ``|e_c| <= e_b``, i.e.
  ``|h - c| <= e_b (|c0 - h0| + tol)``);
* ``filter_step.speedup``: median reference step / median closed-form step, goal >= 100;
* ``filter_step.agreement``: the largest difference between the two commands over the run;
* ``filter_step.batch``: DOF-steps per second of ``step`` on ``(B, 7)`` arrays, B = 10,000,
  goal >= 1e7.

Both implementations are timed in the same run on the same inputs, in interleaved blocks so
that the load of a shared machine affects both. ``--quick``: a tenth of the steps and batch
steps (a few seconds; the figures are noisier). Exit status 1 only when the two disagree (a
correctness failure); missed speed goals are reported with ``"pass": false``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time

import numpy as np
from scipy.optimize import minimize_scalar
from we_filter import WEFilter
from we_filter.core import FilterResult

DOF = 7
GOAL_MEDIAN_US = 15.0
SEED = 20240501
M_R, M_H, E_B, TOL = 0.5, 0.5, 1.0, 0.01


calls = [0]


def reference_step(h, r, h0, r0, c0, xatol=1e-9):
    """Eq. 5 and Eq. 6 per DOF with a numeric optimiser (the literal reading of the paper).

    ``xatol = 1e-9`` makes the optimiser agree with the closed form to 1e-8; scipy's default
    (1e-5) halves its cost and leaves errors of about 5e-6 (reported separately).
    """
    c = np.empty(DOF)
    for i in range(DOF):
        s_r = 1.0 if r0[i] - h0[i] >= 0 else -1.0
        e_R = (h[i] - r[i]) / ((r0[i] - h0[i]) + s_r * TOL)  # Eq. 2
        if abs(e_R) < E_B:  # Eq. 5
            c[i] = h[i]
            continue
        rho = E_B * (abs(c0[i] - h0[i]) + TOL)  # |e_c| <= e_b
        lo = max(min(h[i], r[i]), h[i] - rho)
        hi = min(max(h[i], r[i]), h[i] + rho)
        if hi - lo <= 0.0:
            c[i] = lo
            continue

        def neg_effort(x, i=i):
            return -(
                0.5 * M_R * (c0[i] ** 2 - x * x) + 0.5 * M_H * (h0[i] ** 2 - h[i] ** 2)
            )  # Eq. 3

        calls[0] += 1
        c[i] = minimize_scalar(
            neg_effort, bounds=(lo, hi), method="bounded", options={"xatol": xatol}
        ).x  # Eq. 6
    return c


def stream(steps: int) -> tuple[np.ndarray, np.ndarray]:
    """A random-walk operator and planner with noise: a mix of accepted and rejected DOF."""
    rng = np.random.default_rng(SEED)
    base = np.cumsum(rng.normal(0.0, 0.02, (steps, DOF)), axis=0) * 0.2
    return base + rng.normal(0.0, 0.03, (steps, DOF)), base + rng.normal(0.0, 0.03, (steps, DOF))


def departures(cases: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Agreement on the previous step, then a departure larger than tol in every DOF."""
    rng = np.random.default_rng(SEED + 2)
    prev = rng.normal(0.0, 0.1, (cases, DOF))
    h = prev + rng.normal(0.0, 0.05, (cases, DOF))
    gap = rng.uniform(2.0 * TOL, 0.2, (cases, DOF)) * rng.choice([-1.0, 1.0], (cases, DOF))
    return prev, h, h + gap


def emit(**fields: object) -> None:
    print(json.dumps(fields), flush=True)


BLOCK = 1000  # steps per block; each block starts with REF_PER_BLOCK reference steps
REF_PER_BLOCK = 15


def time_stream(f: WEFilter, steps: int) -> tuple[list[int], list[int], float]:
    """Per-step times (ns) of both implementations on one stream, and their largest difference.

    The reference runs on the first steps of every block, with the closed form's state path, so
    that both are sampled across the whole run; the closed form is timed on the other steps.
    """
    H, R = stream(steps)
    f.reset()
    fast: list[int] = []
    ref: list[int] = []
    worst = 0.0
    h0 = r0 = c0 = np.zeros(DOF)
    for k in range(steps):
        h, r = H[k], R[k]
        res, gap = timed_step(f, h, r, k, fast, ref, (h0, r0, c0))
        worst = max(worst, gap)
        h0, r0, c0 = h, r, res.u_con
    return fast, ref, worst


def timed_step(
    f: WEFilter,
    h: np.ndarray,
    r: np.ndarray,
    k: int,
    fast: list[int],
    ref: list[int],
    previous: tuple[np.ndarray, np.ndarray, np.ndarray],
    xatol: float = 1e-9,
) -> tuple[FilterResult, float]:
    """Step ``k`` of a run: on a block's first steps the reference (from the ``previous``
    ``h0, r0, c0``) is timed (into ``ref``) and the closed form compared with it (the gap
    returned); on the others the closed form is timed (into ``fast``), gap 0."""
    clock = time.perf_counter_ns
    if k % BLOCK < REF_PER_BLOCK:
        t0 = clock()
        c = reference_step(h, r, *previous, xatol=xatol)
        ref.append(clock() - t0)
        res = f.step(h, r)
        return res, float(np.abs(c - res.u_con).max())
    t0 = clock()
    res = f.step(h, r)
    fast.append(clock() - t0)
    return res, 0.0


def time_departures(
    f: WEFilter, cases: int, xatol: float = 1e-9
) -> tuple[list[int], list[int], float]:
    """Per-step times (ns) of a step that rejects every DOF (Eq. 6 solved 7 times), in blocks."""
    prev, H, R = departures(cases)
    fast: list[int] = []
    ref: list[int] = []
    worst = 0.0
    for k in range(cases):
        f.reset()
        f.step(prev[k], prev[k])
        h, r, p = H[k], R[k], prev[k]
        res, gap = timed_step(f, h, r, k, fast, ref, (p, p, p), xatol)
        worst = max(worst, gap)
        if res.accepted.any():
            raise AssertionError("departure case accepted a DOF")
    return fast, ref, worst


def report(
    workload: str, fast: list[int], ref: list[int], worst: float, goal: bool, agree: float = 1e-6
) -> bool:
    median_fast = statistics.median(fast) / 1e3
    median_ref = statistics.median(ref) / 1e3
    ratio = median_ref / median_fast
    fields: dict[str, object] = {"pass": ratio >= 100.0} if goal else {}
    emit(
        name=f"filter_step.{workload}",
        dof=DOF,
        steps=len(fast),
        median_us=round(median_fast, 3),
        p90_us=round(float(np.percentile(fast, 90)) / 1e3, 3),
        goal_median_us=GOAL_MEDIAN_US,
        load_1min=round(os.getloadavg()[0], 2),
        cores=os.cpu_count(),
        **{"pass": median_fast <= GOAL_MEDIAN_US},
    )
    emit(
        name=f"filter_step.{workload}.scipy_reference",
        dof=DOF,
        steps=len(ref),
        median_us=round(median_ref, 1),
    )
    emit(
        name=f"filter_step.{workload}.speedup",
        ratio=round(ratio, 1),
        goal=100.0 if goal else None,
        **fields,
    )
    emit(name=f"filter_step.{workload}.agreement", max_abs_diff=worst, **{"pass": worst < agree})
    return worst < agree


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="tiny sizes (a few seconds)")
    quick = parser.parse_args(argv).quick
    steps = 2_000 if quick else 20_000
    f = WEFilter(DOF, m_r=M_R, m_h=M_H, e_bound=E_B, tolerance=TOL)
    H, R = stream(200)
    for k in range(200):  # warm-up
        f.step(H[k], R[k])
    ok = report("departure", *time_departures(f, steps), goal=True)
    ok &= report(
        "departure_default_xatol", *time_departures(f, steps, xatol=1e-5), goal=False, agree=1e-4
    )
    calls[0] = 0
    ok &= report("stream", *time_stream(f, steps), goal=False)
    share = calls[0] / (steps // BLOCK * REF_PER_BLOCK * DOF)
    emit(name="filter_step.stream.rejected_share", share=round(share, 3))

    B, K = (10_000, 3) if quick else (10_000, 30)
    rng = np.random.default_rng(SEED + 1)
    HB, RB = rng.normal(0.0, 0.1, (K, B, DOF)), rng.normal(0.0, 0.1, (K, B, DOF))
    fb = WEFilter(DOF, m_r=M_R, m_h=M_H, e_bound=E_B, tolerance=TOL)
    fb.step(HB[0], RB[0])
    t0 = time.perf_counter()
    for k in range(K):
        fb.step(HB[k], RB[k])
    rate = B * DOF * K / (time.perf_counter() - t0)
    emit(
        name="filter_step.batch",
        batch=B,
        dof=DOF,
        steps=K,
        dof_steps_per_s=round(rate),
        goal=1e7,
        **{"pass": rate >= 1e7},
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
