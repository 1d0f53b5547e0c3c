"""we_numeric's solver option: trust-constr beside SLSQP, the same Eq. 6, the same reporting."""

import pytest
from we_filter.errors import WEFilterError
from we_filter.numeric import METHODS, NumericWEFilter


def _rejected_step(f: NumericWEFilter):
    # Step 1 accepted (c0 = h0 = 0.1); step 2 jumps away from u_R: |e_R| >= e_b, Eq. 6 solved.
    f.step([0.1], [0.1])
    return f.step([0.5], [0.1])


@pytest.mark.parametrize("method", METHODS)
def test_with_epsilon_both_solvers_converge_inside_the_box(method):
    out = _rejected_step(NumericWEFilter(dof=1, epsilon=1e-3, method=method))
    assert out.solved[0]
    assert out.converged[0]
    assert 0.1 <= out.u_con[0] <= 0.5
    assert not out.violated[0]


def test_slsqp_and_trust_constr_agree_on_eq_6_with_epsilon():
    a = _rejected_step(NumericWEFilter(dof=1, epsilon=1e-3, method="SLSQP")).u_con[0]
    b = _rejected_step(NumericWEFilter(dof=1, epsilon=1e-3, method="trust-constr")).u_con[0]
    assert a == pytest.approx(b, abs=2e-3)


def test_an_unknown_method_is_refused_by_name():
    with pytest.raises(
        WEFilterError, match="method must be one of SLSQP, trust-constr; got 'cobyla'"
    ):
        NumericWEFilter(dof=1, method="cobyla")
