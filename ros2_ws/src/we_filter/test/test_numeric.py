"""NumericWEFilter: the paper's numeric solution of Eq. 6 (SLSQP) read literally, against a grid."""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import FrozenInstanceError

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from we_filter import FilterResult, WEFilter, WEFilterError
from we_filter.numeric import (
    NOT_SOLVED,
    NumericResult,
    NumericStats,
    NumericWEFilter,
)

DOF = 7
unit = st.floats(-1.0, 1.0, allow_nan=False, allow_subnormal=False)
action = st.lists(unit, min_size=DOF, max_size=DOF).map(np.array)
sequence = st.lists(st.tuples(action, action), min_size=1, max_size=5)
tolerance = st.floats(0.0, 0.3, allow_subnormal=False)
epsilon = st.one_of(st.just(0.0), st.floats(0.0, 0.3, allow_subnormal=False))
e_bound = st.floats(0.0, 2.0, allow_subnormal=False)

SLSQP_FTOL = 1e-6  # SciPy's default ftol of SLSQP: its stopping test on the objective -W_c
SLSQP_INCOMPATIBLE = 4  # SLSQP exit mode "Inequality constraints incompatible"
M_R = 0.5


def grid_argmax(h, r, h0, c0, den, e_b, m_r=M_R, m_h=0.5, n=200_001):
    """Eq. 6 for one DOF by brute force: the grid point of the box with the largest W_c.

    Feasibility is Eq. 4 read literally in floating point, ``|(h - x) / den| <= e_b``: with
    ``den = 0`` every point is ±inf or NaN (at x = h) and none is feasible; then None.
    """
    grid = np.linspace(min(h, r), max(h, r), n)
    with np.errstate(divide="ignore", invalid="ignore"):
        feasible = np.abs((h - grid) / den) <= e_b
    if not feasible.any():
        return None
    x = grid[feasible]
    W = m_r / 2 * (c0**2 - x**2) + m_h / 2 * (h0**2 - h**2)  # Eq. 3
    return float(x[np.argmax(W)])


def literal_denominator(c0, h0, eps):
    d = c0 - h0
    return d + (eps if d >= 0.0 else -eps)  # Eq. 4: (c0 - h0) + s'*epsilon, s' = +1 at 0


def tracker_stream(seed, steps=2000, dof=6, rate_hz=30.0):
    """Operator: slow sines (0.05-0.2 m/s, 0.1-0.3 Hz) plus tracker noise (sigma 0.01 m/s);
    planner: the same motion 0.3 s late at 80% amplitude, with its own small noise (0.002)."""
    rng = np.random.default_rng(seed)
    t = np.arange(steps)[:, None] / rate_hz
    A = rng.uniform(0.05, 0.2, dof)
    f = rng.uniform(0.1, 0.3, dof)
    phase = rng.uniform(0.0, 2.0 * np.pi, dof)
    intent = A * np.sin(2.0 * np.pi * f * t + phase)
    plan = 0.8 * A * np.sin(2.0 * np.pi * f * (t - 0.3) + phase)
    return intent + rng.normal(0.0, 0.01, intent.shape), plan + rng.normal(0.0, 0.002, plan.shape)


@pytest.fixture(scope="module")
def stream_run():
    """The tracker stream (seed 0) through the literal mode: filter and per-step records."""
    H, R = tracker_stream(0)
    f = NumericWEFilter(6, m_r=M_R, tolerance=0.01, epsilon=0.0)
    records = []
    for h, r in zip(H, R, strict=True):
        h0, _, c0 = f.state or (np.zeros(6),) * 3
        records.append((h, r, h0, c0, f.step(h, r)))
    return f, records


def solves(records):
    for h, r, h0, c0, res in records:
        for i in np.nonzero(res.solved)[0]:
            yield h[i], r[i], h0[i], c0[i], res, i


# --- the burst case ---------------------------------------------------------------------------

BURST = [0.1, 1.0, 1.0, 1.0, 1.0]  # u_H; u_R stays 0.1


def test_burst_literal_mode_applies_u_r_where_the_closed_form_applies_0_99():
    f = NumericWEFilter(1, tolerance=0.01)
    out = [f.step([h], [0.1]) for h in BURST]
    assert out[1].u_con[0] == 0.1  # u_R: SLSQP gave up at x0
    assert not out[1].converged[0]
    assert out[1].status[0] == SLSQP_INCOMPATIBLE
    assert out[1].e_c_literal[0] == math.inf
    closed = WEFilter(1, tolerance=0.01)
    closed_out = [closed.step([h], [0.1]).u_con[0] for h in BURST]
    assert closed_out == pytest.approx([0.1, 0.99, 1.0, 1.0, 1.0], abs=1e-15)


def test_burst_later_steps_are_accepted_by_eq_5_in_both_modes():
    # e_R = 0.9 / ((0.1 - 1.0) - 0.01): |e_R| = 0.989 < 1 once the burst has lasted one step.
    f, w = NumericWEFilter(1, tolerance=0.01), WEFilter(1, tolerance=0.01)
    num = [f.step([h], [0.1]) for h in BURST]
    ref = [w.step([h], [0.1]) for h in BURST]
    assert [bool(x.accepted[0]) for x in num] == [True, False, True, True, True]
    assert [bool(x.accepted[0]) for x in ref] == [True, False, True, True, True]
    assert [x.u_con[0] for x in num] == [0.1, 0.1, 1.0, 1.0, 1.0]
    assert f.stats == NumericStats(solved=1, converged=0, returned_x0=1, violated=1)


def test_positive_epsilon_removes_the_degeneracy_of_the_burst():
    f = NumericWEFilter(1, tolerance=0.01, epsilon=0.01)
    out = [f.step([h], [0.1]) for h in BURST[:2]]
    assert out[1].converged[0]
    assert out[1].u_con[0] == pytest.approx(0.99, abs=1e-9)  # the closed form's command
    assert out[1].e_c_literal[0] == pytest.approx(1.0, abs=1e-7)


def test_reported_e_c_is_the_core_diagnostic_and_e_c_literal_the_constraint():
    f = NumericWEFilter(1, tolerance=0.01)
    f.step([0.1], [0.1])
    res = f.step([1.0], [0.1])
    assert res.e_c[0] == pytest.approx((1.0 - 0.1) / 0.01)  # Eq. 2 with tol, as every mode
    assert res.e_c_literal[0] == math.inf  # Eq. 4 without tolerance: c0 = h0


# --- the seeded tracker stream -----------------------------------------------------------------


def test_literal_solver_fails_on_most_rejected_steps_of_a_tracker_stream(stream_run):
    f, _ = stream_run
    s = f.stats
    measured = (
        f"failure rate {s.failure_rate:.4f} (x0 rate {s.x0_rate:.4f}) over {s.solved} solves, "
        f"{s.converged} converged, {s.violated} violating |e_c| <= 1"
    )
    # Measured 0.9283 on seed 0 and 0.923-0.942 on seeds 0-9 with SciPy 1.13.1.
    assert 0.85 <= s.failure_rate <= 0.99, measured
    assert s.solved > 2000, measured


def test_every_failed_solve_returns_x0_where_the_literal_problem_is_infeasible(stream_run):
    _, records = stream_run
    failed = 0
    for h, r, h0, c0, res, i in solves(records):
        if res.converged[i]:
            continue
        failed += 1
        assert res.u_con[i] == r  # x0 = u_R
        assert res.returned_x0[i]
        assert res.status[i] == SLSQP_INCOMPATIBLE
        assert c0 == h0  # the previous step was accepted
        assert grid_argmax(h, r, h0, c0, literal_denominator(c0, h0, 0.0), 1.0, n=101) is None
    assert failed > 0


def test_converged_solves_match_a_grid_maximiser_of_eq_6_to_slsqps_ftol(stream_run):
    _, records = stream_run
    compared, worst_W, worst_x = 0, 0.0, 0.0
    for h, r, h0, c0, res, i in solves(records):
        if not res.converged[i]:
            continue
        x_ref = grid_argmax(h, r, h0, c0, literal_denominator(c0, h0, 0.0), 1.0)
        assert x_ref is not None
        x = res.u_con[i]
        worst_W = max(worst_W, abs(M_R / 2 * (x_ref**2 - x**2)))  # |W_c(x_ref) - W_c(x)|
        worst_x = max(worst_x, abs(x - x_ref))
        compared += 1
    measured = f"{compared} converged solves, max |dW_c| {worst_W:.3g}, max |dx| {worst_x:.3g}"
    assert compared > 50, measured
    assert worst_W <= SLSQP_FTOL, measured
    # W_c is flat near its maximum: an ftol-sized gap in W_c is sqrt(2 ftol / m_R) in x.
    assert worst_x <= math.sqrt(2.0 * SLSQP_FTOL / M_R), measured


def test_stats_are_the_sums_of_the_per_step_flags(stream_run):
    f, records = stream_run
    total = [
        sum(int(getattr(rec[4], k).sum()) for rec in records) for k in NumericStats.__annotations__
    ]
    assert NumericStats(*total) == f.stats


# --- properties --------------------------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(seq=sequence, tol=tolerance, eps=epsilon, e_b=e_bound)
def test_output_stays_in_the_box_between_u_h_and_u_r(seq, tol, eps, e_b):
    f = NumericWEFilter(DOF, e_bound=e_b, tolerance=tol, epsilon=eps)
    for h, r in seq:
        c = f.step(h, r).u_con
        assert np.all(np.minimum(h, r) <= c)
        assert np.all(c <= np.maximum(h, r))


@settings(max_examples=60, deadline=None)
@given(seq=sequence, tol=tolerance, eps=epsilon, e_b=e_bound)
def test_eq_5_acceptance_and_accepted_commands_equal_the_closed_forms(seq, tol, eps, e_b):
    f = NumericWEFilter(DOF, e_bound=e_b, tolerance=tol, epsilon=eps)
    w = WEFilter(DOF, e_bound=e_b, tolerance=tol)
    for h, r in seq:
        num, ref = f.step(h, r), w.step(h, r)
        np.testing.assert_array_equal(num.accepted, ref.accepted)
        np.testing.assert_array_equal(num.e_r, ref.e_r)
        np.testing.assert_array_equal(num.u_con[ref.accepted], ref.u_con[ref.accepted])
        np.testing.assert_array_equal(num.solved, ~ref.accepted)


def test_batch_equals_independent_single_sessions():
    H, R = tracker_stream(3, steps=40, dof=3)
    Hb, Rb = H.reshape(20, 2, 3), R.reshape(20, 2, 3)  # B = 2 sessions of 20 steps
    batch = NumericWEFilter(3, tolerance=0.01)
    singles = [NumericWEFilter(3, tolerance=0.01) for _ in range(2)]
    for k in range(20):
        rb = batch.step(Hb[k], Rb[k])
        for b, f in enumerate(singles):
            rs = f.step(Hb[k, b], Rb[k, b])
            np.testing.assert_array_equal(rb.u_con[b], rs.u_con)
            np.testing.assert_array_equal(rb.status[b], rs.status)
    assert batch.stats.solved == sum(f.stats.solved for f in singles) > 0
    assert batch.stats.converged == sum(f.stats.converged for f in singles)


# --- result, state, counters --------------------------------------------------------------------


def test_result_is_a_frozen_filter_result_with_input_shapes():
    res = NumericWEFilter(2, tolerance=0.01).step([[0.1, 0.0]], [[0.1, 0.5]])
    assert isinstance(res, NumericResult)
    assert isinstance(res, FilterResult)
    for name in ("u_con", "solved", "converged", "returned_x0", "violated", "status"):
        assert getattr(res, name).shape == (1, 2)
    with pytest.raises(FrozenInstanceError):
        res.status = None  # type: ignore[misc]


def test_accepted_dof_reports_no_solve():
    res = NumericWEFilter(2, tolerance=0.01).step([0.1, 0.0], [0.1, 0.5])
    assert res.accepted.tolist() == [True, False]
    assert res.status[0] == NOT_SOLVED
    assert res.solved.tolist() == [False, True]
    assert not res.converged[0]
    assert not res.returned_x0[0]
    assert not res.violated[0]


def test_reset_keeps_the_stats_and_clear_stats_zeroes_them():
    f = NumericWEFilter(1, tolerance=0.01)
    f.step([0.5], [0.0])
    f.reset()
    assert f.state is None
    assert f.stats.solved == 1
    f.clear_stats()
    assert f.stats == NumericStats()
    assert f.stats.failure_rate == 0.0


@pytest.mark.parametrize(
    ("u_h", "u_r", "match"),
    [([0.1, math.nan], [0.0, 0.0], "u_h must be finite"), ([0.1], [0.0], "shape")],
)
def test_refused_step_changes_neither_state_nor_stats(u_h, u_r, match):
    f = NumericWEFilter(2, tolerance=0.01)
    f.step([0.5, 0.5], [0.0, 0.0])
    state, stats = f.state, f.stats
    with pytest.raises(WEFilterError, match=match):
        f.step(u_h, u_r)
    np.testing.assert_array_equal(f.state, state)
    assert f.stats == stats


@pytest.mark.parametrize(
    ("epsilon_value", "match"),
    [
        (-0.01, "epsilon must be finite and >= 0"),
        (math.inf, "epsilon must be finite and >= 0"),
        (math.nan, "epsilon must not contain NaN"),
        ("wide", "epsilon must be a number"),
        ([0.0, 0.1], r"epsilon must be a scalar or have shape \(3,\)"),
    ],
)
def test_bad_epsilon_raises_naming_it(epsilon_value, match):
    with pytest.raises(WEFilterError, match=match):
        NumericWEFilter(3, epsilon=epsilon_value)


def test_per_dof_epsilon_applies_to_each_component():
    f = NumericWEFilter(2, tolerance=0.01, epsilon=[0.0, 0.01])
    res = f.step([1.0, 1.0], [0.1, 0.1])  # start: c0 = h0 = 0 in both DOF
    assert res.u_con[0] == 0.1
    assert res.u_con[1] == pytest.approx(0.99, abs=1e-9)


def test_missing_scipy_raises_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "scipy.optimize", None)
    with pytest.raises(WEFilterError, match="'we_numeric' needs SciPy"):
        NumericWEFilter(1)


def test_scipy_is_imported_only_when_the_numeric_mode_is_built():
    code = (
        "import sys, we_filter, we_filter.session\n"
        "from we_filter.factory import MODES, make_filter\n"
        "[make_filter(m).step([0.1] * 7, [0.2] * 7) for m in MODES if 'numeric' not in m]\n"
        "before = any(k.split('.')[0] == 'scipy' for k in sys.modules)\n"
        "make_filter('we_numeric')\n"
        "print(before, 'scipy.optimize' in sys.modules)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    assert out.stdout.split() == ["False", "True"]
