"""WEFilter: closed form of Eq. 6 against numeric references, its consequences, batch, errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar
from we_filter import DEFAULT_TOLERANCE, FilterResult, WEFilter, WEFilterError
from we_filter.core import relative_disagreement, work_energy

DOF = 7
unit = st.floats(-1.0, 1.0, allow_nan=False, allow_subnormal=False)
action = st.lists(unit, min_size=DOF, max_size=DOF).map(np.array)
sequence = st.lists(st.tuples(action, action), min_size=1, max_size=6)
tolerance = st.floats(0.0, 0.3, allow_subnormal=False)
e_bound = st.floats(0.0, 2.0, allow_subnormal=False)
mass = st.floats(0.01, 5.0)


def reference_command(h, r, h0, r0, c0, tol, e_b, m_r, m_h, lower=-np.inf, upper=np.inf, n=4001):
    """Eq. 5/6 read literally for one DOF: dense grid between h and r, pick the largest W_c."""
    e_R = relative_disagreement(np.array(h), np.array(r), np.array(h0), np.array(r0), np.array(tol))
    if abs(float(e_R)) < e_b and lower <= h <= upper:
        return h, True
    # Candidates: a dense grid plus the points where a constraint becomes active (|e_c| = e_b,
    # the bounds of U); every candidate is then checked literally against Eq. 6's constraints.
    slack = e_b * (abs(c0 - h0) + tol)
    edges = [h, r, 0.0, h - slack, h + slack, lower, upper]
    grid = np.concatenate(
        [np.linspace(min(h, r), max(h, r), n), [x for x in edges if np.isfinite(x)]]
    )
    grid = grid[(grid >= min(h, r)) & (grid <= max(h, r))]
    e_c = relative_disagreement(
        np.full_like(grid, h),
        grid,
        np.full_like(grid, h0),
        np.full_like(grid, c0),
        np.full_like(grid, tol),
    )
    feasible = (np.abs(e_c) <= e_b * (1 + 1e-9) + 1e-12) & (grid >= lower) & (grid <= upper)
    if not feasible.any():
        return None, False
    cand = grid[feasible]
    W = work_energy(
        cand, np.full_like(cand, h), np.full_like(cand, c0), np.full_like(cand, h0), m_r, m_h
    )
    # W_c differences below the rounding of K = m_R/2 c0^2 + ... are ties: take the first of
    # them in the order of |c| so that floating-point noise does not decide the argmax.
    ties = W.max() - 1e-12 * (1.0 + abs(W.max())) <= W
    return float(cand[ties][np.argmin(np.abs(cand[ties]))]), False


def run(f: WEFilter, steps):
    return [f.step(h, r) for h, r in steps]


@settings(max_examples=150, deadline=None)
@given(seq=sequence, tol=tolerance, e_b=e_bound, m_r=mass, m_h=mass)
def test_closed_form_matches_dense_grid_maximiser(seq, tol, e_b, m_r, m_h):
    f = WEFilter(DOF, m_r=m_r, m_h=m_h, e_bound=e_b, tolerance=tol)
    for h, r in seq:
        prev = f.state or (np.zeros(DOF),) * 3
        res = f.step(h, r)
        for i in range(DOF):
            c_ref, acc_ref = reference_command(
                h[i], r[i], prev[0][i], prev[1][i], prev[2][i], tol, e_b, m_r, m_h
            )
            assert bool(res.accepted[i]) == acc_ref
            spacing = abs(h[i] - r[i]) / 4000
            assert res.u_con[i] == pytest.approx(c_ref, abs=spacing + 1e-12)
            W = work_energy(res.u_con[i], h[i], prev[2][i], prev[0][i], m_r, m_h)
            W_ref = work_energy(c_ref, h[i], prev[2][i], prev[0][i], m_r, m_h)
            assert W_ref - 1e-12 <= W  # closed form at least as good as every feasible grid point


@settings(max_examples=60, deadline=None)
@given(h=unit, r=unit, h0=unit, r0=unit, tol=st.floats(0.001, 0.3), e_b=st.floats(0.1, 2.0))
def test_closed_form_matches_scipy_bounded_minimiser_of_the_feasible_interval(
    h, r, h0, r0, tol, e_b
):
    f = WEFilter(1, e_bound=e_b, tolerance=tol)
    f.step([h0], [r0])
    c0 = f.state[2][0]
    res = f.step([h], [r])
    if res.accepted[0]:
        assert res.u_con[0] == h
        return
    rho = e_b * (abs(c0 - h0) + tol)
    lo, hi = max(min(h, r), h - rho), min(max(h, r), h + rho)
    if hi - lo < 1e-9:
        assert res.u_con[0] == pytest.approx(h, abs=1e-9)
        return
    opt = minimize_scalar(
        lambda c: -work_energy(c, h, c0, h0, 0.5, 0.5),
        bounds=(lo, hi),
        method="bounded",
        options={"xatol": 1e-10},
    )
    assert res.u_con[0] == pytest.approx(opt.x, abs=1e-6)


def test_paper_example_rejected_component_moves_towards_zero_by_tol():
    f = WEFilter(1, tolerance=0.01)
    res = f.step([0.1], [-0.2])  # start: h0=r0=c0=0, e_R = 0.3/0.01 = 30
    assert res.e_r[0] == pytest.approx(30.0)
    assert not res.accepted[0]
    assert res.u_con[0] == pytest.approx(0.09)  # |h - c| <= e_b*tol
    assert res.e_c[0] == pytest.approx(1.0)
    assert res.effort[0] == pytest.approx(0.25 * (0 - 0.09**2) + 0.25 * (0 - 0.01))


def test_agreeing_human_is_accepted_outright():
    f = WEFilter(2, tolerance=0.05)
    res = f.step([0.1, -0.2], [0.12, -0.17])
    np.testing.assert_array_equal(res.accepted, [True, True])
    np.testing.assert_array_equal(res.u_con, [0.1, -0.2])
    np.testing.assert_allclose(res.e_c, [0.0, 0.0])


def test_opposite_actions_with_enough_slack_give_zero():
    f = WEFilter(1, tolerance=0.5)
    res = f.step([0.2], [-0.8])  # e_R = 2 > 1, rho = 0.5 reaches 0
    assert not res.accepted[0]
    assert res.u_con[0] == 0.0


@settings(max_examples=100, deadline=None)
@given(seq=sequence, tol=tolerance, e_b=e_bound)
def test_output_never_reverses_sign_nor_exceeds_human_magnitude(seq, tol, e_b):
    f = WEFilter(DOF, e_bound=e_b, tolerance=tol)
    for h, r in seq:
        c = f.step(h, r).u_con
        assert np.all(c * h >= 0.0)
        assert np.all(np.abs(c) <= np.abs(h))


@settings(max_examples=60, deadline=None)
@given(seq=sequence, tol=tolerance, m_h=mass, m_r=mass)
def test_masses_change_the_effort_but_never_the_command(seq, tol, m_h, m_r):
    a = WEFilter(DOF, tolerance=tol)
    b = WEFilter(DOF, m_r=m_r, m_h=m_h, tolerance=tol)
    for h, r in seq:
        ra, rb = a.step(h, r), b.step(h, r)
        np.testing.assert_array_equal(ra.u_con, rb.u_con)
        np.testing.assert_array_equal(ra.accepted, rb.accepted)


def test_m_h_enters_the_effort_linearly():
    a = WEFilter(1, m_h=0.5)
    b = WEFilter(1, m_h=1.5)
    ra, rb = a.step([0.3], [0.1]), b.step([0.3], [0.1])
    assert ra.u_con[0] == rb.u_con[0]
    assert rb.effort[0] - ra.effort[0] == pytest.approx(0.5 * 1.0 * (0.0 - 0.3**2))


@settings(max_examples=60, deadline=None)
@given(seq=st.lists(st.tuples(action, action), min_size=2, max_size=10), e_b=e_bound)
def test_zero_tolerance_pins_command_to_human_forever(seq, e_b):
    f = WEFilter(DOF, e_bound=e_b, tolerance=0.0)
    for h, r in seq:
        res = f.step(h, r)
        np.testing.assert_array_equal(res.u_con, h)


def test_zero_tolerance_keeps_an_accepted_component_on_the_human():
    f = WEFilter(1, tolerance=0.0)
    f.step([0.1], [0.3])  # deviation 0 at start
    assert f.step([0.2], [0.1]).accepted[0]  # e_R = 0.1/0.2 = 0.5 < 1
    for h, r in [(0.2, -0.5), (0.4, 0.0), (-0.1, 0.6)]:
        assert f.step([h], [r]).u_con[0] == h


@settings(max_examples=80, deadline=None)
@given(
    seq=st.lists(st.tuples(action, action), min_size=2, max_size=10),
    tol=tolerance,
    e_b=st.floats(0.0, 1.0),
)
def test_drift_from_the_human_grows_at_most_e_b_tol_per_step(seq, tol, e_b):
    f = WEFilter(DOF, e_bound=e_b, tolerance=tol)
    d0 = np.zeros(DOF)
    for h, r in seq:
        d = np.abs(h - f.step(h, r).u_con)
        assert np.all(d <= e_b * (d0 + tol) + 1e-12)  # the Eq. 6 constraint itself
        assert np.all(d - d0 <= e_b * tol + 1e-12)
        d0 = d


@settings(max_examples=40, deadline=None)
@given(seqs=st.lists(sequence.filter(lambda s: len(s) == 4), min_size=1, max_size=5), tol=tolerance)
def test_batch_equals_independent_single_sessions(seqs, tol):
    batch = WEFilter(DOF, tolerance=tol)
    singles = [WEFilter(DOF, tolerance=tol) for _ in seqs]
    for t in range(4):
        H = np.stack([s[t][0] for s in seqs])
        R = np.stack([s[t][1] for s in seqs])
        rb = batch.step(H, R)
        assert rb.u_con.shape == (len(seqs), DOF)
        for b, f in enumerate(singles):
            rs = f.step(seqs[b][t][0], seqs[b][t][1])
            for name in ("u_con", "accepted", "e_r", "e_c", "effort"):
                np.testing.assert_array_equal(getattr(rb, name)[b], getattr(rs, name))


@settings(max_examples=150, deadline=None)
@given(
    seq=sequence,
    tol=st.floats(1e-6, 0.3),
    e_b=e_bound,
    m_r=mass,
    m_h=st.one_of(st.just(0.5), mass),
    bounds=st.one_of(
        st.none(),
        st.tuples(st.floats(-1.0, 0.0, allow_subnormal=False), st.floats(0.0, 1.0)),
    ),
)
def test_one_session_path_is_identical_to_the_vectorised_path(seq, tol, e_b, m_r, m_h, bounds):
    # (dof,) inputs take the DOF-by-DOF float path, (1, dof) inputs the numpy path.
    kwargs = {"m_r": m_r, "m_h": m_h, "e_bound": e_b, "tolerance": tol, "bounds": bounds}
    one, vectorised = WEFilter(DOF, **kwargs), WEFilter(DOF, **kwargs)
    for h, r in seq:
        a, b = one.step(h, r), vectorised.step(h[None], r[None])
        for name in ("u_con", "accepted", "e_r", "e_c", "effort"):
            x, y = getattr(a, name), getattr(b, name)[0]
            np.testing.assert_array_equal(x, y)
            np.testing.assert_array_equal(np.signbit(x), np.signbit(y))  # zeros of one sign
        for x, y in zip(one.state, vectorised.state, strict=True):
            np.testing.assert_array_equal(x, y[0])


def test_per_dof_tolerance_applies_to_each_component():
    f = WEFilter(2, tolerance=[0.0, 0.05])
    res = f.step([0.1, 0.1], [0.0, 0.0])
    np.testing.assert_allclose(res.u_con, [0.1, 0.05])


def test_scalar_and_uniform_per_dof_tolerance_agree():
    a, b = WEFilter(3, tolerance=0.02), WEFilter(3, tolerance=[0.02] * 3)
    for h, r in [([0.1, -0.1, 0.3], [0.0, 0.2, 0.25]), ([0.2, 0.0, -0.1], [0.1, 0.1, 0.1])]:
        np.testing.assert_array_equal(a.step(h, r).u_con, b.step(h, r).u_con)


def test_bounds_clamp_the_replacement_within_u():
    f = WEFilter(1, tolerance=0.01, bounds=(-0.05, 0.05))
    res = f.step([0.04], [0.5])  # rejected; F = [0.04, 0.05], closest to zero 0.04 in U
    assert res.u_con[0] == pytest.approx(0.04)


def test_human_outside_bounds_is_not_accepted_and_command_stays_in_u():
    f = WEFilter(2, tolerance=1.0, bounds=([-0.1, -1.0], [0.1, 1.0]))
    res = f.step([0.3, 0.3], [0.3, 0.3])  # agree, but DOF 0 exceeds U
    np.testing.assert_array_equal(res.accepted, [False, True])
    np.testing.assert_allclose(res.u_con, [0.1, 0.3])


def test_bounds_excluding_the_whole_interval_return_the_bound_on_the_human_side():
    f = WEFilter(1, tolerance=0.01, bounds=(-0.1, 0.1))
    res = f.step([-0.5], [-0.4])  # F = [-0.5, -0.49], all below lower bound
    assert res.u_con[0] == pytest.approx(-0.1)
    assert abs(res.e_c[0]) > f.e_bound  # the violated restitution constraint is reported


def test_bounds_must_contain_zero():
    with pytest.raises(WEFilterError, match="contain zero"):
        WEFilter(2, bounds=(0.1, 1.0))


def test_result_is_a_frozen_dataclass_with_input_shapes():
    res = WEFilter(DOF).step(np.zeros(DOF), np.zeros(DOF))
    assert isinstance(res, FilterResult)
    assert res.accepted.dtype == np.bool_
    for name in ("u_con", "accepted", "e_r", "e_c", "effort"):
        assert getattr(res, name).shape == (DOF,)
    with pytest.raises(AttributeError):
        res.u_con = np.ones(DOF)  # type: ignore[misc]


def test_mutating_inputs_or_outputs_does_not_change_the_state():
    f = WEFilter(2)
    h, r = np.array([0.1, 0.2]), np.array([0.0, 0.2])
    res = f.step(h, r)
    h[:] = 9.0
    res.u_con[:] = 9.0
    h0, r0, c0 = f.state
    np.testing.assert_array_equal(h0, [0.1, 0.2])
    np.testing.assert_allclose(c0, [0.09, 0.2])


def test_reset_returns_to_the_zero_state():
    f, fresh = WEFilter(2), WEFilter(2)
    f.step([0.3, -0.3], [0.1, 0.2])
    f.reset()
    assert f.state is None
    a, b = f.step([0.2, 0.1], [0.1, 0.1]), fresh.step([0.2, 0.1], [0.1, 0.1])
    np.testing.assert_array_equal(a.u_con, b.u_con)


def test_reset_allows_a_new_batch_size():
    f = WEFilter(2)
    f.step(np.zeros((3, 2)), np.zeros((3, 2)))
    with pytest.raises(WEFilterError, match="reset"):
        f.step(np.zeros(2), np.zeros(2))
    f.reset()
    assert f.step(np.zeros(2), np.zeros(2)).u_con.shape == (2,)


def test_default_tolerance_is_the_documented_value():
    assert DEFAULT_TOLERANCE == 0.01
    np.testing.assert_array_equal(WEFilter().tolerance, np.full(7, 0.01))


@pytest.mark.parametrize(
    ("u_h", "u_r", "match"),
    [
        (np.zeros(6), np.zeros(6), r"shape \(7,\)"),
        (np.zeros((2, 3, 7)), np.zeros((2, 3, 7)), "shape"),
        (np.zeros((0, 7)), np.zeros((0, 7)), "B >= 1"),
        (np.zeros(7), np.zeros((1, 7)), "differ"),
        ([np.nan] + [0.0] * 6, np.zeros(7), "u_h must be finite"),
        (np.zeros(7), [0.0] * 6 + [np.inf], "u_r must be finite"),
        (np.zeros(7), [0.0] * 6 + [-np.inf], "u_r must be finite"),
        (["a"] * 7, np.zeros(7), "numeric"),
        (np.zeros((1, 7)), np.zeros((1, 7)), "session's shape"),
    ],
)
def test_bad_input_raises_and_leaves_the_state_unchanged(u_h, u_r, match):
    f = WEFilter(DOF)
    f.step(np.full(DOF, 0.2), np.full(DOF, -0.1))
    before = f.state
    with pytest.raises(WEFilterError, match=match):
        f.step(u_h, u_r)
    after = f.state
    for x, y in zip(before, after, strict=True):
        np.testing.assert_array_equal(x, y)


def test_error_is_a_value_error():
    with pytest.raises(ValueError, match="u_h"):
        WEFilter(2).step([np.nan, 0.0], [0.0, 0.0])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"m_r": 0.0}, "m_r"),
        ({"m_r": -1.0}, "m_r"),
        ({"m_r": float("nan")}, "m_r"),
        ({"m_h": -0.1}, "m_h"),
        ({"tolerance": -0.01}, "tolerance"),
        ({"tolerance": [0.01] * 6}, "tolerance"),
        ({"tolerance": float("inf")}, "tolerance"),
        ({"tolerance": float("nan")}, "tolerance"),
        ({"e_bound": -1.0}, "e_bound"),
        ({"e_bound": "x"}, "e_bound"),
        ({"dof": 0}, "dof"),
        ({"dof": 2.5}, "dof"),
        ({"dof": True}, "dof"),
        ({"bounds": (0.1,)}, "bounds"),
        ({"bounds": (-1.0, float("nan"))}, "NaN"),
    ],
)
def test_bad_configuration_raises_naming_the_parameter(kwargs, match):
    with pytest.raises(WEFilterError, match=match):
        WEFilter(**kwargs)


def test_relative_disagreement_with_zero_denominator():
    z = np.zeros(3)
    e = relative_disagreement(np.array([0.0, 0.1, -0.1]), z, z, z, z)
    np.testing.assert_array_equal(e, [0.0, np.inf, -np.inf])


def test_relative_disagreement_adds_tolerance_to_the_magnitude():
    e = relative_disagreement(
        np.array([0.5, 0.5]),
        np.array([0.0, 0.0]),
        np.array([0.0, 0.3]),
        np.array([0.3, 0.0]),
        np.array([0.2, 0.2]),
    )
    np.testing.assert_allclose(e, [0.5 / 0.5, 0.5 / -0.5])


def test_negative_zero_inputs_keep_the_positive_sign_convention_of_eq_2():
    f = WEFilter(1, tolerance=0.01)
    f.step([0.0], [-0.0])  # r0 - h0 would be -0.0 without normalisation
    assert f.step([0.1], [0.0]).e_r[0] == pytest.approx(10.0)  # s = +1 at 0


def test_a_lone_bad_value_in_a_batch_is_refused():
    f = WEFilter(2)
    h = np.zeros((3, 2))
    h[2, 1] = np.nan
    with pytest.raises(WEFilterError, match="u_h must be finite"):
        f.step(h, np.zeros((3, 2)))
    assert f.state is None


@settings(max_examples=100, deadline=None)
@given(
    seq=st.lists(st.tuples(action, action), min_size=1, max_size=4),
    tol=tolerance,
    e_b=e_bound,
    lower=st.floats(-1.0, 0.0, allow_subnormal=False),
    upper=st.floats(0.0, 1.0, allow_subnormal=False),
)
def test_closed_form_with_bounds_matches_dense_grid_or_returns_the_human_side_bound(
    seq, tol, e_b, lower, upper
):
    f = WEFilter(DOF, e_bound=e_b, tolerance=tol, bounds=(lower, upper))
    for h, r in seq:
        prev = f.state or (np.zeros(DOF),) * 3
        res = f.step(h, r)
        assert np.all((res.u_con >= lower) & (res.u_con <= upper))
        for i in range(DOF):
            args = (h[i], r[i], prev[0][i], prev[1][i], prev[2][i], tol, e_b, 0.5, 0.5)
            c_ref, acc_ref = reference_command(*args, lower=lower, upper=upper)
            assert bool(res.accepted[i]) == acc_ref
            if c_ref is None:  # U excludes the whole feasible interval
                assert res.u_con[i] == pytest.approx(upper if h[i] > 0 else lower, abs=1e-12)
            else:
                assert res.u_con[i] == pytest.approx(c_ref, abs=abs(h[i] - r[i]) / 4000 + 1e-12)
