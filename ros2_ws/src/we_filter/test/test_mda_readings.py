"""The two further readings of the paper's MDA: per-DOF sign checks, a unit-scaled dot product."""

import numpy as np
import pytest
from we_filter.errors import WEFilterError
from we_filter.factory import UNIT_SCALE, make_filter, unit_weights
from we_filter.parameters import FilterSessionConfig


def test_mda_per_dof_zeroes_only_the_dofs_that_disagree():
    f = make_filter("mda_per_dof", dof=3)
    out = f.step([0.1, 0.2, -0.3], [0.1, -0.2, -0.1])
    np.testing.assert_array_equal(out.u_con, [0.1, 0.0, -0.3])
    np.testing.assert_array_equal(out.accepted, [True, False, True])


def test_mda_rejects_the_whole_vector_where_mda_per_dof_keeps_the_agreeing_dof():
    # u_H = (1, 1), u_R = (1, -1): u_H·u_R = 0 is not > 0.
    assert np.all(make_filter("mda", dof=2).step([1.0, 1.0], [1.0, -1.0]).u_con == 0.0)
    per_dof = make_filter("mda_per_dof", dof=2).step([1.0, 1.0], [1.0, -1.0])
    np.testing.assert_array_equal(per_dof.u_con, [1.0, 0.0])


def test_mda_scaled_compares_fractions_of_the_speed_limits():
    # 0.1 m/s forward against 0.3 rad/s back: the plain dot product 0.1*0.1 - 0.3*0.1 < 0 rejects;
    # scaled, (0.1/0.5)(0.1/0.5) - (0.3/1)(0.1/1) = 0.04 - 0.03 > 0 accepts.
    h = [0.1, 0.0, 0.0, 0.3, 0.0, 0.0]
    r = [0.1, 0.0, 0.0, -0.1, 0.0, 0.0]
    assert not make_filter("mda", dof=6).step(h, r).accepted.any()
    scaled = make_filter("mda_scaled", dof=6).step(h, r)
    assert scaled.accepted.all()
    np.testing.assert_array_equal(scaled.u_con, h)


def test_unit_scale_is_the_sessions_default_limits():
    c = FilterSessionConfig()
    limits = (c.max_linear,) * 3 + (c.max_angular,) * 3 + (c.max_gripper,)
    assert limits == UNIT_SCALE
    assert unit_weights(6) == pytest.approx((4.0, 4.0, 4.0, 1.0, 1.0, 1.0))
    assert unit_weights(7)[6] == pytest.approx(100.0)


def test_mda_scaled_refuses_a_channel_it_has_no_scale_for():
    with pytest.raises(WEFilterError, match="needs 1, 6 or 7 DOF.*got 3"):
        make_filter("mda_scaled", dof=3)


def test_weights_must_be_positive_and_one_per_dof():
    with pytest.raises(WEFilterError, match="weights must be 2 finite numbers > 0"):
        make_filter("mda", dof=2, weights=[1.0, 0.0])


@pytest.mark.parametrize(
    ("mode", "method", "epsilon"),
    [
        ("we_numeric", "SLSQP", 0.0),
        ("we_numeric_eps1e-6", "SLSQP", 1e-6),
        ("we_numeric_eps1e-3", "SLSQP", 1e-3),
        ("we_numeric_tc", "trust-constr", 0.0),
        ("we_numeric_tc_eps1e-3", "trust-constr", 1e-3),
    ],
)
def test_the_numeric_modes_fix_solver_and_epsilon(mode, method, epsilon):
    f = make_filter(mode, dof=2)
    assert f.method == method
    np.testing.assert_array_equal(f.epsilon, [epsilon, epsilon])
