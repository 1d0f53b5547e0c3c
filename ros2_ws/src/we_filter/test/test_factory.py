"""make_filter builds every mode of docs/conventions.md with clear errors."""

from __future__ import annotations

import numpy as np
import pytest
from we_filter import MIGFilter, OCIPFilter, PassThrough, WEFilter, WEFilterError
from we_filter.factory import MODES, make_filter, mode_parameters
from we_filter.numeric import NumericWEFilter


def test_modes_are_the_conventions_modes_and_the_numeric_reading():
    assert MODES == (
        "we", "mda", "mda_per_dof", "mda_scaled", "ocip_robot", "mig", "passthrough", "we_numeric",
        "we_numeric_eps1e-6", "we_numeric_eps1e-3", "we_numeric_tc", "we_numeric_tc_eps1e-6",
        "we_numeric_tc_eps1e-3",
    )  # fmt: skip


@pytest.mark.parametrize(
    ("mode", "cls", "post"),
    [
        ("we", WEFilter, None),
        ("mda", OCIPFilter, "zero"),
        ("ocip_robot", OCIPFilter, "robot"),
        ("mig", MIGFilter, "zero"),
        ("passthrough", PassThrough, None),
        ("we_numeric", NumericWEFilter, None),
    ],
)
def test_make_filter_builds_the_mode(mode, cls, post):
    f = make_filter(mode, dof=4)
    assert type(f) is cls
    assert f.dof == 4
    if post is not None:
        assert f.post_rejection == post


def test_make_filter_passes_parameters():
    f = make_filter("we", dof=2, tolerance=[0.0, 0.1], e_bound=0.5)
    assert f.e_bound == 0.5
    np.testing.assert_array_equal(f.tolerance, [0.0, 0.1])


def test_make_filter_passes_numeric_parameters():
    f = make_filter(
        "we_numeric", dof=2, m_r=2.0, m_h=0.0, e_bound=0.5, tolerance=0.02, epsilon=[0.0, 0.1]
    )
    assert (f.m_r, f.m_h, f.e_bound) == (2.0, 0.0, 0.5)
    np.testing.assert_array_equal(f.tolerance, [0.02, 0.02])
    np.testing.assert_array_equal(f.epsilon, [0.0, 0.1])


def test_mda_with_component_scope():
    f = make_filter("mda", scope="component")
    res = f.step([0.1] + [0.0] * 6, [0.1] + [-0.1] * 6)
    assert res.accepted[0]
    assert not res.accepted[1:].any()


def test_unknown_mode_names_the_modes():
    with pytest.raises(WEFilterError, match="unknown filter mode 'wee'.*we, mda"):
        make_filter("wee")


def test_unknown_parameter_names_it_and_the_allowed_ones():
    with pytest.raises(WEFilterError, match="does not take parameter.*e_bound.*takes: scope"):
        make_filter("mda", e_bound=1.0)


def test_parameter_fixed_by_the_mode_is_refused():
    with pytest.raises(WEFilterError, match="post_rejection"):
        make_filter("ocip_robot", post_rejection="zero")


def test_bad_parameter_value_raises_we_filter_error():
    with pytest.raises(WEFilterError, match="tolerance"):
        make_filter("we", tolerance=-1.0)


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"epsilon": -1.0}, "epsilon must be finite and >= 0"),
        ({"epsilon": "x"}, "epsilon must be a number"),
        ({"e_bound": -0.5}, "e_bound must be finite"),
        ({"m_r": 0.0}, "m_r must be finite and > 0"),
        ({"tolerance": float("nan")}, "tolerance must not contain NaN"),
        ({"bounds": (-1.0, 1.0)}, "does not take parameter.*bounds.*takes: m_r"),
    ],
)
def test_bad_numeric_parameter_raises_we_filter_error(params, match):
    with pytest.raises(WEFilterError, match=match):
        make_filter("we_numeric", **params)


def test_mode_parameters_lists_the_keywords():
    assert mode_parameters("we") == ("m_r", "m_h", "e_bound", "tolerance", "bounds")
    assert mode_parameters("we_numeric") == (
        "m_r", "m_h", "e_bound", "tolerance", "epsilon", "method"
    )  # fmt: skip
    assert "post_rejection" in mode_parameters("mig")
    assert "post_rejection" not in mode_parameters("mda")
