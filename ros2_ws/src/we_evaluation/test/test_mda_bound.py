"""Eq. 7 <= 1 - Eq. 8 holds for MDA's whole-vector zero fallback only, not for per-DOF MDA."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from we_evaluation.metrics import action_acceptance, mean_cosine_distance, zero_fallback_slack
from we_filter.factory import make_filter

vectors = st.lists(st.floats(-1.0, 1.0, allow_nan=False), min_size=3, max_size=3)


def test_per_dof_mda_breaks_the_bound_with_the_counter_example():
    # u_H = (1, 1), u_R = (1, -1): per DOF the first is kept, the second zeroed, u_con = (1, 0).
    out = make_filter("mda_per_dof", dof=2).step([1.0, 1.0], [1.0, -1.0])
    h, c = np.array([[1.0, 1.0]]), out.u_con[np.newaxis, :]
    eq8, eq7 = action_acceptance(h, c), mean_cosine_distance(h, c)
    assert eq8 == 1.0
    assert eq7 == pytest.approx(1.0 - 1.0 / math.sqrt(2.0))  # 0.2929
    assert round(eq7, 2) == 0.29
    assert zero_fallback_slack(eq7, eq8) == pytest.approx(-0.2929, abs=1e-4)


@given(st.lists(st.tuples(vectors, vectors), min_size=1, max_size=20))
def test_whole_vector_mda_keeps_the_bound_on_any_run(steps):
    f = make_filter("mda", dof=3)
    h = np.array([s[0] for s in steps])
    c = np.array([f.step(u_h, u_r).u_con for u_h, u_r in steps])
    slack = zero_fallback_slack(mean_cosine_distance(h, c), action_acceptance(h, c))
    assert slack >= -1e-12
