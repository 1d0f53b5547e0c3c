"""The experiment: episode layout, configuration checks, worker processes."""

from __future__ import annotations

import pytest
from we_evaluation.episode import EpisodeResult, EpisodeSettings, EpisodeSpec
from we_evaluation.errors import EvaluationError
from we_evaluation.executors import DaskExecutor, LocalPoolExecutor
from we_evaluation.experiment import (
    ExperimentConfig,
    episode_specs,
    ignored_filter_parameters,
    run_experiment,
)

TINY = EpisodeSettings(time_limit=2.0)


def _fake_result(spec: EpisodeSpec) -> EpisodeResult:
    return EpisodeResult(
        mode=spec.mode, index=spec.index, seed=spec.seed, profile=spec.profile,
        success=spec.index % 2 == 0, failure_reason="" if spec.index % 2 == 0 else "timeout",
        knocked_over=False, completion_time=10.0 + spec.index if spec.index % 2 == 0 else None,
        duration=12.0, steps=360, cosine_distance_eq7=0.1, action_acceptance_eq8=0.9,
        per_dof_acceptance_eq5=0.8, regrasps=0, stalls=0, clamped_steps=0,
    )  # fmt: skip


def test_every_mode_runs_every_episode_with_profiles_in_turn():
    config = ExperimentConfig(modes=("we", "mda"), episodes=4, profiles=("careful", "aggressive"))
    specs = episode_specs(config)
    assert [(s.mode, s.index) for s in specs] == [(m, i) for i in range(4) for m in ("we", "mda")]
    assert [s.profile for s in specs if s.mode == "we"] == [
        "careful",
        "aggressive",
        "careful",
        "aggressive",
    ]
    assert [s.record for s in specs] == [True, True] + [False] * 6


def test_results_come_back_per_mode_in_episode_order():
    config = ExperimentConfig(modes=("we", "autonomy"), episodes=3)
    seen = []
    result = run_experiment(config, on_result=seen.append, runner=_fake_result)
    assert len(seen) == 6
    assert [r.index for r in result.episodes["we"]] == [0, 1, 2]
    assert [r.mode for r in result.episodes["autonomy"]] == ["autonomy"] * 3


def _failing(spec: EpisodeSpec) -> EpisodeResult:
    raise RuntimeError("arm exploded")


def test_a_failing_episode_is_reported_by_mode_index_and_seed():
    config = ExperimentConfig(modes=("mda",), episodes=1, seed=5)
    with pytest.raises(EvaluationError, match=r"mda #0 \(seed 5.*arm exploded"):
        run_experiment(config, runner=_failing)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"modes": ()}, "at least one mode"),
        ({"modes": ("we", "wef")}, "unknown mode"),
        ({"modes": ("we", "we")}, "twice"),
        ({"episodes": 0}, "episodes"),
        ({"workers": 0}, "workers"),
        ({"seed": -1}, "seed"),
        ({"episodes": 2.5}, "episodes"),
        ({"profiles": ("lazy",)}, "unknown operator profile"),
        ({"record_index": 3}, "record_index"),
    ],
)
def test_bad_configuration_is_refused_by_name(changes, message):
    base = {"modes": ("we",), "episodes": 3}
    with pytest.raises(EvaluationError, match=message):
        ExperimentConfig(**{**base, **changes})


@pytest.mark.slow
def test_results_do_not_depend_on_the_number_of_workers():
    base = {"modes": ("we", "autonomy"), "episodes": 2, "seed": 3, "settings": TINY}
    one = run_experiment(ExperimentConfig(workers=1, **base))
    two = run_experiment(ExperimentConfig(workers=2, **base))
    assert one.episodes == two.episodes
    assert one.recorded("we").trace is not None


def test_a_filter_parameter_that_no_mode_takes_is_refused_by_name():
    settings = EpisodeSettings(e_bound=2.0)
    with pytest.raises(
        EvaluationError, match="e_bound is taken by none of the modes mda, autonomy"
    ):
        ExperimentConfig(modes=("mda", "autonomy"), episodes=1, settings=settings)


def test_a_filter_value_the_session_refuses_is_refused_before_any_episode_runs():
    with pytest.raises(EvaluationError, match="parameter 'tolerance'"):
        ExperimentConfig(modes=("we",), episodes=1, settings=EpisodeSettings(tolerance=5.0))


def test_the_modes_that_ignore_a_parameter_are_named():
    settings = EpisodeSettings(e_bound=2.0, tolerance=0.02)
    modes = ("we", "mda", "autonomy")
    assert ignored_filter_parameters(modes, settings) == {
        "e_bound": ("mda", "autonomy"),
        "tolerance": ("autonomy",),
    }


class _RecordingExecutor:
    """Runs in this process, backwards, and remembers what it ran."""

    description = "recording"

    def __init__(self) -> None:
        self.items = []

    def map(self, fn, items, on_result=None):
        self.items = list(items)
        results = [fn(item) for item in reversed(items)][::-1]
        for result in results:
            if on_result is not None:
                on_result(result)
        return results


def test_the_executor_given_runs_every_episode_and_results_stay_in_episode_order():
    executor = _RecordingExecutor()
    config = ExperimentConfig(modes=("we", "mda"), episodes=3)
    result = run_experiment(config, runner=_fake_result, executor=executor)
    assert len(executor.items) == 6
    assert [r.index for r in result.episodes["mda"]] == [0, 1, 2]


def test_without_a_record_index_no_episode_keeps_its_traces():
    config = ExperimentConfig(modes=("we",), episodes=2, record_index=None)
    assert [s.record for s in episode_specs(config)] == [False, False]


def test_a_scheduler_runs_the_experiment_on_dask():
    config = ExperimentConfig(modes=("we",), episodes=1, scheduler="tcp://10.0.0.5:8786")
    assert isinstance(config.executor, DaskExecutor)
    assert isinstance(ExperimentConfig(modes=("we",), episodes=1).executor, LocalPoolExecutor)


def test_several_seeds_run_every_episode_of_each_and_record_only_the_first_seeds():
    config = ExperimentConfig(modes=("we", "mda"), episodes=2, seeds=(3, 7))
    specs = episode_specs(config)
    assert [(s.seed, s.index, s.mode) for s in specs] == [
        (seed, i, m) for seed in (3, 7) for i in range(2) for m in ("we", "mda")
    ]
    assert [(s.seed, s.index) for s in specs if s.record] == [(3, 0), (3, 0)]
    result = run_experiment(config, runner=_fake_result)
    assert [(r.seed, r.index) for r in result.episodes["mda"]] == [(3, 0), (3, 1), (7, 0), (7, 1)]


@pytest.mark.parametrize("seeds", [(), (1, 1), (-1,), (True,)])
def test_bad_seeds_are_refused_with_their_value(seeds):
    with pytest.raises(EvaluationError, match="seeds=.* must be distinct integers >= 0"):
        ExperimentConfig(modes=("we",), episodes=1, seeds=seeds)
