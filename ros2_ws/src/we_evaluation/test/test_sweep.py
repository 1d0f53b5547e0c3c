"""``we_sweep``: the grid of cells, their statistics, the files written, the argument checks."""

from __future__ import annotations

import csv
import json

import pytest
from we_evaluation.episode import EpisodeResult, EpisodeSettings, EpisodeSpec
from we_evaluation.errors import EvaluationError
from we_evaluation.executors import LocalPoolExecutor
from we_evaluation.sweep import SweepConfig, cell_rows, main, run_sweep, write_sweep

SHORT = EpisodeSettings(time_limit=1.0)


def _grid(config: SweepConfig) -> list[tuple]:
    return [(c.mode, c.tolerance, c.tolerance_per_second, c.e_bound) for c in config.cells]


def test_each_mode_gets_the_axes_its_filter_takes():
    config = SweepConfig(
        modes=("we", "mda", "autonomy"), tolerances=(0.0, 0.05), e_bounds=(0.5, 2.0)
    )
    assert _grid(config) == [
        ("we", 0.0, None, 0.5),
        ("we", 0.05, None, 0.5),
        ("we", 0.0, None, 2.0),
        ("we", 0.05, None, 2.0),
        ("mda", 0.0, None, None),
        ("mda", 0.05, None, None),
        ("autonomy", None, None, None),
    ]


def test_tolerance_per_second_cells_run_at_tol_over_the_control_rate():
    settings = EpisodeSettings(control_rate=60.0)
    config = SweepConfig(modes=("we",), tolerances_per_second=(0.6, 1.2), settings=settings)
    assert [c.settings.filter_overrides["tolerance"] for c in config.cells] == [0.01, 0.02]


def test_the_masses_go_to_every_cell_whose_mode_takes_them():
    config = SweepConfig(modes=("mda", "autonomy"), settings=EpisodeSettings(m_r=2.0))
    assert [c.settings.m_r for c in config.cells] == [2.0, None]


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"modes": ("mda",), "e_bounds": (1.0,)}, "e_bound is taken by none of the modes mda"),
        ({"tolerances": (0.1,), "tolerances_per_second": (3.0,)}, "exclude each other"),
        ({"tolerances": (0.1, 0.1)}, "name a value twice"),
        ({"tolerances": (0.0, 2.0)}, r"with tolerance=2.0: parameter 'tolerance'"),
        ({"settings": EpisodeSettings(e_bound=1.0)}, "must be unset"),
        ({"modes": ()}, "at least one mode"),
        ({"episodes": 0}, "episodes"),
    ],
)
def test_a_bad_grid_is_refused_by_name(changes, message):
    with pytest.raises(EvaluationError, match=message):
        SweepConfig(**{"modes": ("we",), **changes})


def _fake(spec: EpisodeSpec) -> EpisodeResult:
    """Episode i: success when i is even, knock-over when i == 1, tempering for i < 2 only."""
    i = spec.index
    return EpisodeResult(
        mode=spec.mode, index=i, seed=spec.seed, profile=spec.profile, success=i % 2 == 0,
        failure_reason="" if i % 2 == 0 else "knocked_over", knocked_over=i == 1,
        completion_time=20.0 if i % 2 == 0 else None, duration=20.0, steps=600,
        cosine_distance_eq7=0.1 * i, action_acceptance_eq8=1.0 - 0.1 * i,
        per_dof_acceptance_eq5=0.5, regrasps=0, stalls=0, clamped_steps=0,
        max_linear_step=0.1 * (i + 1), burst_tempering=[0.2, 0.4][i] if i < 2 else None,
    )  # fmt: skip


def _fake_sweep(**changes) -> list[dict]:
    config = SweepConfig(**{"modes": ("we",), "episodes": 4, "e_bounds": (1.0,), **changes})
    return cell_rows(run_sweep(config, runner=_fake, executor=LocalPoolExecutor(1)))


def test_a_cells_row_has_its_rates_and_means():
    (row,) = _fake_sweep()
    assert (row["mode"], row["e_bound"], row["episodes"], row["successes"]) == ("we", 1.0, 4, 2)
    assert row["success_rate"] == pytest.approx(0.5)  # Laplace (2 + 1) / (4 + 2)
    assert (row["knock_overs"], row["knock_over_rate"]) == (1, 0.25)
    assert row["completion_time_s"] == pytest.approx(20.0)
    assert row["cosine_distance_eq7_mean"] == pytest.approx(0.15)
    assert row["action_acceptance_eq8_mean"] == pytest.approx(0.85)
    assert row["action_acceptance_eq8_low"] < 0.85 < row["action_acceptance_eq8_high"]
    assert (row["burst_tempering_n"], row["burst_tempering_mean"]) == (2, pytest.approx(0.3))
    assert row["max_linear_step_max"] == pytest.approx(0.4)
    assert row["max_linear_step_mean"] == pytest.approx(0.25)


def test_the_row_shows_the_filters_values_in_force():
    (row,) = _fake_sweep(tolerances_per_second=(0.6,))
    assert (row["tolerance"], row["tolerance_per_second"]) == (pytest.approx(0.02), 0.6)
    assert (row["m_r"], row["m_h"]) == (0.5, 0.5)  # the node's defaults


def test_every_cell_meets_the_same_episodes():
    config = SweepConfig(modes=("we", "mda"), tolerances=(0.0, 0.1), episodes=2, seed=9)
    result = run_sweep(config, runner=_fake, executor=LocalPoolExecutor(1))
    assert {tuple((r.index, r.seed, r.profile) for r in rs) for rs in result.results} == {
        ((0, 9, "careful"), (1, 9, "aggressive"))
    }


def test_write_sweep_writes_the_tables_and_a_plot_per_metric(tmp_path):
    config = SweepConfig(modes=("we", "autonomy"), tolerances=(0.0, 0.1), episodes=3)
    result = run_sweep(config, runner=_fake, executor=LocalPoolExecutor(1))
    names = {p.name for p in write_sweep(result, tmp_path)}
    assert {"sweep.csv", "episodes.csv", "sweep.json", "sweep.png",
            "sweep_success_rate.png", "sweep_knock_over_rate.png",
            "sweep_per_dof_acceptance_eq5.png", "sweep_action_acceptance_eq8.png",
            "sweep_cosine_distance_eq7.png", "sweep_burst_tempering.png",
            "sweep_max_linear_step.png"} <= names  # fmt: skip
    with (tmp_path / "sweep.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [(r["mode"], r["tolerance"]) for r in rows] == [
        ("we", "0.0"), ("we", "0.1"), ("autonomy", "")
    ]  # fmt: skip
    with (tmp_path / "episodes.csv").open() as f:
        assert len(list(csv.DictReader(f))) == 9
    data = json.loads((tmp_path / "sweep.json").read_text())
    assert data["config"]["executor"] == "local pool of 1 worker"
    assert len(data["cells"]) == 3


def test_a_tiny_real_sweep_runs_from_the_command_line(tmp_path, capsys):
    out = tmp_path / "sweep"
    argv = ["--modes", "we", "mda", "--tolerance", "0", "0.05", "--e-bound", "2",
            "--episodes", "1", "--time-limit", "1", "--workers", "1", "--no-plots",
            "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "e_bound is ignored for mode mda" in err
    assert "4 cells x 1 episodes x 1 seed(s) = 4 episodes" in err
    with (out / "sweep.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [(r["mode"], r["tolerance"], r["e_bound"]) for r in rows] == [
        ("we", "0.0", "2.0"), ("we", "0.05", "2.0"), ("mda", "0.0", ""), ("mda", "0.05", "")
    ]  # fmt: skip
    assert all(0.0 <= float(r["action_acceptance_eq8_mean"]) <= 1.0 for r in rows)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--tolerance", "0.1", "--tolerance-per-second", "3"], "not allowed with argument"),
        (["--modes", "mda", "--e-bound", "1", "2"], "e_bound is taken by none"),
        (["--tolerance", "0", "x"], "'x' is not a number"),
        (["--workers", "2", "--scheduler", "tcp://h:8786"], "exclude each other"),
    ],
)
def test_bad_sweep_arguments_are_refused_with_a_clear_message(tmp_path, capsys, argv, message):
    with pytest.raises(SystemExit) as exit_info:
        main([*argv, "--out", str(tmp_path / "out")])
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err


def test_a_mode_without_a_filter_has_no_filter_values_in_its_row():
    config = SweepConfig(modes=("autonomy",), episodes=1)
    (row,) = cell_rows(run_sweep(config, executor=LocalPoolExecutor(1), runner=_fake))
    assert [row[k] for k in ("tolerance", "tolerance_per_second", "e_bound", "m_r", "m_h")] == [
        None
    ] * 5


def _operator_fake(spec: EpisodeSpec) -> EpisodeResult:
    """Pass-through knocks the object over in episode 1 when the tremor is large; we never."""
    knocked = (
        spec.mode == "passthrough"
        and spec.index == 1
        and (dict(spec.settings.operator_params)["tremor"] > 0.01)
    )
    return EpisodeResult(
        mode=spec.mode, index=spec.index, seed=spec.seed, profile=spec.profile,
        success=not knocked, failure_reason="knocked_over" if knocked else "",
        knocked_over=knocked, completion_time=None if knocked else 20.0, duration=20.0,
        steps=600, cosine_distance_eq7=0.0 if spec.mode == "passthrough" else 0.01 * spec.index,
        action_acceptance_eq8=1.0, per_dof_acceptance_eq5=1.0, regrasps=0, stalls=0,
        clamped_steps=0, max_linear_step=0.2,
    )  # fmt: skip


def test_operator_axes_make_a_cell_per_value_and_mode():
    config = SweepConfig(modes=("we", "passthrough"), operator_grid=(("tremor", (0.004, 0.02)),))
    assert [(c.mode, c.operator_params) for c in config.cells] == [
        ("we", (("tremor", 0.004),)),
        ("passthrough", (("tremor", 0.004),)),
        ("we", (("tremor", 0.02),)),
        ("passthrough", (("tremor", 0.02),)),
    ]


def test_each_cell_is_compared_pair_by_pair_with_passthrough_at_the_same_operator_values():
    config = SweepConfig(
        modes=("we", "passthrough"), episodes=4, operator_grid=(("tremor", (0.004, 0.02)),)
    )
    rows = cell_rows(run_sweep(config, runner=_operator_fake, executor=LocalPoolExecutor(1)))
    calm, noisy = rows[0], rows[2]
    assert (calm["mode"], calm["operator_tremor"], noisy["operator_tremor"]) == ("we", 0.004, 0.02)
    assert calm["vs_passthrough_knocked_over_diff"] == 0.0
    assert calm["vs_passthrough_knocked_over_p"] == 1.0
    # At the large tremor pass-through knocks episode 1 over and we does not: -1/4 in rate.
    assert noisy["vs_passthrough_knocked_over_diff"] == pytest.approx(-0.25)
    assert noisy["vs_passthrough_success_diff"] == pytest.approx(0.25)
    assert noisy["vs_passthrough_cosine_distance_eq7_diff"] == pytest.approx(0.015)
    assert rows[1]["vs_passthrough_success_diff"] is None  # pass-through itself


def test_operator_param_values_are_checked_by_the_profile():
    with pytest.raises(EvaluationError, match="overspeed_factor=0.5.*must be >= 1"):
        SweepConfig(modes=("we",), operator_grid=(("overspeed_factor", (0.5,)),))


def test_operator_param_argument_names_a_profile_field(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["--out", str(tmp_path / "o"), "--operator-param", "jitter=1,2"])
    assert "NAME one of reaction_delay" in capsys.readouterr().err


def test_the_sweep_table_shows_the_operator_values_and_the_differences_to_passthrough(tmp_path):
    config = SweepConfig(
        modes=("we", "passthrough"), episodes=4, operator_grid=(("tremor", (0.004, 0.02)),)
    )
    result = run_sweep(config, runner=_operator_fake, executor=LocalPoolExecutor(1))
    write_sweep(result, tmp_path, plots=False)
    lines = (tmp_path / "table.md").read_text().splitlines()
    assert lines[2].startswith("| mode | tremor | tol | e_b | successes | knock-overs |")
    assert lines[6].startswith("| we | 0.02 | 0.01 | 1 | 4/4 | 0 |")
    assert "-0.250 [" in lines[6]
