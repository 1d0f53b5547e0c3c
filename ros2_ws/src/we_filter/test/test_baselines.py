"""OCIP / MDA (Eq. 1), MIG and pass-through baselines."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from we_filter import FilterResult, MIGFilter, OCIPFilter, PassThrough, WEFilter, WEFilterError

DOF = 3
unit = st.floats(-1.0, 1.0, allow_nan=False, allow_subnormal=False)
action = st.lists(unit, min_size=DOF, max_size=DOF).map(np.array)


def test_ocip_vector_accepts_when_dot_product_is_positive():
    res = OCIPFilter(DOF).step([0.2, -0.1, 0.0], [0.3, 0.2, 0.5])  # dot = 0.04 > 0
    np.testing.assert_array_equal(res.accepted, [True, True, True])
    np.testing.assert_array_equal(res.u_con, [0.2, -0.1, 0.0])


def test_mda_vector_rejection_stops_the_robot():
    res = OCIPFilter(DOF, post_rejection="zero").step([0.2, -0.5, 0.0], [0.3, 0.2, 0.5])
    np.testing.assert_array_equal(res.accepted, [False, False, False])
    np.testing.assert_array_equal(res.u_con, [0.0, 0.0, 0.0])


def test_ocip_robot_rejection_applies_the_robot_action():
    res = OCIPFilter(DOF, post_rejection="robot").step([0.2, -0.5, 0.0], [0.3, 0.2, 0.5])
    np.testing.assert_array_equal(res.u_con, [0.3, 0.2, 0.5])


def test_ocip_component_scope_decides_each_dof():
    f = OCIPFilter(DOF, post_rejection="robot", scope="component")
    res = f.step([0.2, -0.5, 0.0], [0.3, 0.2, 0.5])
    np.testing.assert_array_equal(res.accepted, [True, False, False])
    np.testing.assert_array_equal(res.u_con, [0.2, 0.2, 0.5])


def test_ocip_zero_dot_product_is_a_rejection():
    res = OCIPFilter(2).step([0.0, 0.0], [0.3, 0.2])
    assert not res.accepted.any()


@settings(max_examples=60, deadline=None)
@given(h=action, r=action)
def test_ocip_vector_decision_is_the_sign_of_eq_1(h, r):
    # The sign of a dot product that is zero in exact arithmetic depends on the summation order
    # (6.9e-18 one way, 0.0 the other): such near-orthogonal pairs have no defined decision.
    assume(abs(float(h @ r)) > 1e-12)
    res = OCIPFilter(DOF).step(h, r)
    assert res.accepted.all() == (float(h @ r) > 0.0)
    assert res.accepted.all() or not res.accepted.any()
    np.testing.assert_array_equal(res.u_con, h if h @ r > 0 else np.zeros(DOF))


def test_ocip_batch_decides_each_row_separately():
    H = np.array([[0.1, 0.1, 0.0], [-0.1, -0.1, 0.0]])
    R = np.array([[0.2, 0.0, 0.0], [0.2, 0.0, 0.0]])
    res = OCIPFilter(DOF).step(H, R)
    np.testing.assert_array_equal(res.accepted, [[True] * 3, [False] * 3])


def test_mig_accepts_a_descent_direction_of_the_given_gradient():
    f = MIGFilter(2)
    res = f.step([0.1, 0.0], [-0.5, 0.0], grad=[-1.0, 0.0])  # ∇J·u_H = -0.1 < 0
    assert res.accepted.all()
    np.testing.assert_array_equal(res.u_con, [0.1, 0.0])


def test_mig_rejects_an_ascent_direction_and_post_rejects():
    zero = MIGFilter(2).step([0.1, 0.0], [0.3, 0.1], grad=[1.0, 0.0])
    robot = MIGFilter(2, post_rejection="robot").step([0.1, 0.0], [0.3, 0.1], grad=[1.0, 0.0])
    np.testing.assert_array_equal(zero.u_con, [0.0, 0.0])
    np.testing.assert_array_equal(robot.u_con, [0.3, 0.1])


@settings(max_examples=40, deadline=None)
@given(h=action, r=action)
def test_mig_without_gradient_equals_ocip_with_the_robot_as_steepest_descent(h, r):
    a, b = MIGFilter(DOF).step(h, r), OCIPFilter(DOF).step(h, r)
    np.testing.assert_array_equal(a.u_con, b.u_con)
    np.testing.assert_array_equal(a.accepted, b.accepted)


def test_mig_component_scope_uses_each_gradient_component():
    res = MIGFilter(2, scope="component").step([0.1, 0.1], [0.0, 0.0], grad=[-1.0, 1.0])
    np.testing.assert_array_equal(res.accepted, [True, False])


def test_mig_gradient_with_wrong_shape_is_refused_and_state_kept():
    f = MIGFilter(2)
    with pytest.raises(WEFilterError, match="grad shape"):
        f.step(np.zeros((1, 2)), np.zeros((1, 2)), grad=[1.0, 0.0])
    with pytest.raises(WEFilterError, match="grad must be finite"):
        f.step([0.1, 0.0], [0.1, 0.0], grad=[np.nan, 0.0])
    assert f.state is None


def test_passthrough_returns_the_human_action():
    res = PassThrough(DOF).step([0.1, -0.2, 0.3], [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(res.u_con, [0.1, -0.2, 0.3])
    assert res.accepted.all()
    np.testing.assert_allclose(res.e_c, 0.0)


def test_baseline_diagnostics_are_the_we_quantities_of_the_output():
    steps = [([0.1, -0.2, 0.3], [0.05, 0.1, 0.3]), ([0.2, 0.1, 0.0], [0.1, 0.2, -0.1])]
    f = OCIPFilter(DOF, post_rejection="robot", scope="component", m_r=0.7, m_h=0.3, tolerance=0.02)
    h0 = r0 = c0 = np.zeros(DOF)
    for h, r in steps:
        h, r = np.array(h), np.array(r)
        res = f.step(h, r)
        c = res.u_con
        np.testing.assert_allclose(
            res.e_r, (h - r) / ((r0 - h0) + np.where(r0 - h0 < 0, -0.02, 0.02))
        )
        np.testing.assert_allclose(
            res.e_c, (h - c) / ((c0 - h0) + np.where(c0 - h0 < 0, -0.02, 0.02))
        )
        np.testing.assert_allclose(res.effort, 0.35 * (c0**2 - c**2) + 0.15 * (h0**2 - h**2))
        h0, r0, c0 = h, r, c


@pytest.mark.parametrize(
    "make", [lambda: OCIPFilter(DOF), lambda: MIGFilter(DOF), lambda: PassThrough(DOF)]
)
def test_every_baseline_returns_a_filter_result_with_bool_accepted(make):
    res = make().step(np.full(DOF, 0.1), np.full(DOF, 0.2))
    assert isinstance(res, FilterResult)
    assert res.accepted.dtype == np.bool_
    assert res.accepted.shape == (DOF,)


@pytest.mark.parametrize("cls", [OCIPFilter, MIGFilter, PassThrough, WEFilter])
def test_every_filter_refuses_nan_and_keeps_its_state(cls):
    f = cls(DOF)
    f.step(np.full(DOF, 0.1), np.full(DOF, 0.2))
    before = f.state
    with pytest.raises(WEFilterError, match="u_r must be finite"):
        f.step(np.zeros(DOF), [0.0, np.inf, 0.0])
    for x, y in zip(before, f.state, strict=True):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("cls", [OCIPFilter, MIGFilter, PassThrough, WEFilter])
def test_every_filter_takes_and_ignores_or_uses_a_gradient_keyword(cls):
    res = cls(DOF).step(np.full(DOF, 0.1), np.full(DOF, 0.2), grad=np.full(DOF, -1.0))
    assert res.u_con.shape == (DOF,)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"post_rejection": "stop"}, "post_rejection"),
        ({"scope": "row"}, "scope"),
        ({"m_r": 0.0}, "m_r"),
    ],
)
@pytest.mark.parametrize("cls", [OCIPFilter, MIGFilter])
def test_bad_baseline_options_raise(cls, kwargs, match):
    with pytest.raises(WEFilterError, match=match):
        cls(DOF, **kwargs)


def test_reset_clears_the_baseline_state():
    f = OCIPFilter(DOF)
    f.step(np.full(DOF, 0.1), np.full(DOF, 0.2))
    f.reset()
    assert f.state is None
