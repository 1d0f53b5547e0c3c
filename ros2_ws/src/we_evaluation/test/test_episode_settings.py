"""The episode settings' filter parameters: which modes take them, tol per second, the session's
checks of their values."""

from __future__ import annotations

import pytest
from we_evaluation.episode import (
    EPISODE_MODES,
    EpisodeSettings,
    filter_session_config,
    make_filter_session,
    mode_filter_parameters,
)
from we_evaluation.errors import EvaluationError


def test_the_we_filters_take_every_parameter_and_the_baselines_all_but_e_bound():
    taken = {mode: mode_filter_parameters(mode) for mode in EPISODE_MODES}
    assert taken["we"] == taken["we_numeric"] == ("m_r", "m_h", "e_bound", "tolerance")
    for mode in ("mda", "ocip_robot", "mig", "passthrough"):
        assert taken[mode] == ("m_r", "m_h", "tolerance")
    assert taken["autonomy"] == ()


def test_given_parameters_reach_the_filter_session_of_a_mode_that_takes_them():
    settings = EpisodeSettings(m_r=2.0, m_h=0.25, e_bound=1.5, tolerance=0.03)
    config = filter_session_config("we", settings)
    assert (config.m_r, config.m_h, config.e_bound, config.tolerance) == (2.0, 0.25, 1.5, 0.03)


def test_a_parameter_a_mode_does_not_take_is_left_at_the_nodes_default():
    default = filter_session_config("mda", EpisodeSettings())
    assert filter_session_config("mda", EpisodeSettings(e_bound=7.0)).e_bound == default.e_bound


def test_unset_parameters_are_the_nodes_defaults():
    assert EpisodeSettings().filter_overrides == {}


@pytest.mark.parametrize(("rate", "tol"), [(30.0, 0.02), (60.0, 0.01), (10.0, 0.06)])
def test_tolerance_per_second_is_divided_by_the_control_rate(rate, tol):
    settings = EpisodeSettings(control_rate=rate, tolerance_per_second=0.6)
    assert filter_session_config("we", settings).tolerance == pytest.approx(tol)


def test_tolerance_and_tolerance_per_second_exclude_each_other():
    with pytest.raises(EvaluationError, match="exclude each other"):
        EpisodeSettings(tolerance=0.01, tolerance_per_second=0.3)


@pytest.mark.parametrize("value", [float("nan"), float("inf"), True, "0.1"])
def test_a_non_number_parameter_is_refused_by_name(value):
    with pytest.raises(EvaluationError, match="e_bound="):
        EpisodeSettings(e_bound=value)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"tolerance": 2.0}, r"with tolerance=2.0: parameter 'tolerance' = 2.0 is not in"),
        ({"m_r": 0.0}, "parameter 'm_r'"),
        ({"e_bound": -1.0}, "parameter 'e_bound'"),
        ({"tolerance_per_second": 60.0}, r"tolerance_per_second=60.0 / control_rate=30.0 Hz"),
    ],
)
def test_a_value_the_filter_session_refuses_is_an_error_naming_the_parameter(changes, message):
    with pytest.raises(EvaluationError, match=message):
        make_filter_session("we", EpisodeSettings(**changes))


def test_operator_params_replace_the_fields_of_every_profile():
    from we_evaluation.episode import OPERATOR_PARAMETERS, operator_profile

    assert {"tremor", "overspeed_rate", "overspeed_factor", "reaction_delay"} <= set(
        OPERATOR_PARAMETERS
    )
    settings = EpisodeSettings(operator_params=(("tremor", 0.02), ("reaction_delay", 0.5)))
    profile = operator_profile("aggressive", settings)
    assert (profile.tremor, profile.reaction_delay, profile.name) == (0.02, 0.5, "aggressive")
    assert operator_profile("careful", EpisodeSettings()).tremor == 0.004


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ((("jitter", 1.0),), "each name once, from reaction_delay"),
        ((("tremor", 1.0), ("tremor", 2.0)), "each name once"),
        ((("tremor", "x"),), "tremor='x' must be a number"),
    ],
)
def test_bad_operator_params_are_refused_by_name(params, match):
    with pytest.raises(EvaluationError, match=match):
        EpisodeSettings(operator_params=params)
