"""``we_eval``: argument checks, a tiny run, the progress bar."""

from __future__ import annotations

import io
import json

import pytest
from we_evaluation import cli
from we_evaluation.cli import build_parser, main
from we_evaluation.episode import filter_session_config
from we_evaluation.executors import DaskExecutor
from we_evaluation.progress import ProgressBar


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--episodes", "0"], "--episodes: 0 must be >= 1"),
        (["--episodes", "many"], "'many' is not an integer"),
        (["--modes", "we,wef"], "unknown mode 'wef'"),
        (["--workers", "0"], "--workers: 0 must be >= 1"),
        (["--seed", "-3"], "--seed: -3 must be >= 0"),
        (["--control-rate", "7"], "must divide"),
        (["--time-limit", "nan"], "finite number > 0"),
        (["--profiles", "sleepy"], "unknown operator profile 'sleepy'"),
        (["--modes", "we", "we"], "twice"),
        (["--tolerance", "2"], "with tolerance=2.0: parameter 'tolerance' = 2.0 is not in"),
        (["--tolerance", "0.1", "--tolerance-per-second", "3"], "not allowed with argument"),
        (["--modes", "mda", "--e-bound", "2"], "e_bound is taken by none of the modes mda"),
        (["--m-r", "heavy"], "--m-r: 'heavy' is not a number"),
        (["--workers", "2", "--scheduler", "tcp://h:8786"], "exclude each other"),
    ],
)
def test_bad_arguments_are_refused_with_a_clear_message(tmp_path, capsys, argv, message):
    with pytest.raises(SystemExit) as exit_info:
        main([*argv, "--out", str(tmp_path / "out")])
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err


def test_out_is_required(capsys):
    with pytest.raises(SystemExit):
        main(["--episodes", "1"])
    assert "--out" in capsys.readouterr().err


def test_out_must_not_be_a_file(tmp_path, capsys):
    target = tmp_path / "file.txt"
    target.write_text("x")
    with pytest.raises(SystemExit):
        main(["--out", str(target)])
    assert "is not a directory" in capsys.readouterr().err


def test_a_missing_operator_bag_is_refused(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["--out", str(tmp_path), "--operator-bag", str(tmp_path / "none")])
    assert "does not exist" in capsys.readouterr().err


def test_modes_may_be_comma_or_space_separated():
    args = build_parser().parse_args(["--modes", "we,mda", "autonomy", "--out", "x"])
    assert [m for group in args.modes for m in group] == ["we", "mda", "autonomy"]


def test_a_tiny_run_writes_every_output_and_prints_the_table(tmp_path, capsys):
    out = tmp_path / "eval"
    code = main(["--modes", "we", "autonomy", "--episodes", "1", "--time-limit", "1",
                 "--workers", "1", "--seed", "2", "--out", str(out)])  # fmt: skip
    assert code == 0
    captured = capsys.readouterr()
    assert "| Success rate (Laplace) |" in captured.out
    assert "we_eval [" in captured.err  # the progress bar
    names = {p.name for p in out.iterdir()}
    assert {"summary.json", "table.md", "figures_per_mode.png", "fig5_commands_we.png",
            "fig6_effort_we.png", "bag_we", "bag_autonomy"} <= names  # fmt: skip
    data = json.loads((out / "summary.json").read_text())
    assert data["config"]["seed"] == 2
    assert data["modes"]["we"]["episodes"] == 1


def test_progress_bar_reports_counts_without_a_terminal():
    stream = io.StringIO()
    bar = ProgressBar(4, stream=stream)
    for _ in range(4):
        bar.advance("we #0 success")
    bar.close()
    lines = stream.getvalue().splitlines()
    assert lines[-1].startswith("we_eval [")
    assert "4/4 episodes" in lines[-1]
    assert "we #0 success" in lines[-1]
    assert "#" * 30 in lines[-1]


def test_whole_action_flag_reaches_the_episode_settings(tmp_path):
    out = tmp_path / "eval"
    code = main(["--modes", "mda", "--episodes", "1", "--time-limit", "0.5", "--workers", "1",
                 "--whole-action", "--no-bags", "--no-plots", "--quiet",
                 "--out", str(out)])  # fmt: skip
    assert code == 0
    assert json.loads((out / "summary.json").read_text())["config"]["whole_action"] is True


def test_limiter_flag_runs_the_filter_with_the_nodes_output_limiter(tmp_path):
    out = tmp_path / "eval"
    code = main(["--modes", "we", "--episodes", "1", "--time-limit", "0.5", "--workers", "1",
                 "--limiter", "--no-bags", "--no-plots", "--quiet", "--out", str(out)])  # fmt: skip
    assert code == 0
    data = json.loads((out / "summary.json").read_text())
    assert data["config"]["output_limiter"] == {"max_linear_accel": 5.0, "max_angular_accel": 10.0}
    assert "Output limiter on" in (out / "table.md").read_text()
    assert data["modes"]["we"]["largest_step"]["linear_m_s"] <= 5.0 / 30.0 * (1 + 1e-9)


def _config_of(monkeypatch, argv: list[str]):
    """The experiment configuration ``we_eval argv`` would run (nothing runs)."""
    seen = []

    def capture(config, on_result=None):
        seen.append(config)
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "run_experiment", capture)
    assert main([*argv, "--quiet", "--out", "unused"]) == 130
    return seen[0]


def test_filter_bounds_reach_every_mode_that_takes_them(monkeypatch):
    argv = ["--modes", "we", "mda", "--e-bound", "2", "--tolerance", "0.03", "--m-r", "1.5"]
    config = _config_of(monkeypatch, argv)
    we, mda = (filter_session_config(m, config.settings) for m in ("we", "mda"))
    assert (we.e_bound, we.tolerance, we.m_r) == (2.0, 0.03, 1.5)
    assert (mda.tolerance, mda.m_r) == (0.03, 1.5)


def test_tolerance_per_second_is_divided_by_the_control_rate(monkeypatch):
    argv = ["--modes", "we", "--tolerance-per-second", "0.6", "--control-rate", "60"]
    config = _config_of(monkeypatch, argv)
    assert filter_session_config("we", config.settings).tolerance == pytest.approx(0.01)


def test_a_parameter_some_modes_ignore_is_said_once(monkeypatch, capsys):
    _config_of(monkeypatch, ["--modes", "we", "mda", "autonomy", "--e-bound", "2"])
    err = capsys.readouterr().err
    assert err.count("e_bound is ignored") == 1
    assert "e_bound is ignored for modes mda, autonomy" in err


def test_scheduler_runs_the_episodes_on_dask(monkeypatch):
    config = _config_of(monkeypatch, ["--modes", "we", "--scheduler", "tcp://10.0.0.5:8786"])
    assert isinstance(config.executor, DaskExecutor)
    assert config.executor.address == "tcp://10.0.0.5:8786"


def test_an_unreachable_scheduler_fails_with_exit_code_1(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("we_evaluation.executors.DASK_TIMEOUT", 1.0)
    argv = ["--modes", "we", "--episodes", "1", "--scheduler", "tcp://127.0.0.1:9", "--quiet",
            "--out", str(tmp_path / "out")]  # fmt: skip
    assert main(argv) == 1
    assert "cannot reach the Dask scheduler" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_seeds_reach_the_experiment_and_the_default_modes_leave_out_the_solver_variants(
    monkeypatch,
):
    config = _config_of(monkeypatch, ["--seeds", "3", "4"])
    assert config.run_seeds == (3, 4)
    assert "mda_per_dof" in config.modes
    assert "mda_scaled" in config.modes
    assert not any(m.startswith("we_numeric_") for m in config.modes)
