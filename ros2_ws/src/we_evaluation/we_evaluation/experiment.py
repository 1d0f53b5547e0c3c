"""The experiment: filter modes × episodes, run by an executor (local processes or a Dask cluster).

Every episode is a pure function of ``(base seed, episode index, mode, settings)``
(:func:`we_evaluation.episode.episode_seeds`); the executor, the worker that runs it and the number
of workers change nothing. Episode ``i`` of every mode shares the seed, the operator profile, the
planner's goal noise and the operator's random stream (common random numbers), so the modes are
compared on the same scenarios and their differences are the filters'.

The settings' filter parameters (``m_r``, ``m_h``, ``e_bound``, ``tolerance``) go to every mode
whose filter takes them; a parameter that no mode of the experiment takes is refused
(:func:`check_filter_parameters`), one that only some take is ignored by the others
(:func:`ignored_filter_parameters`, for the command line to say so once).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from functools import partial

from sim_operator.profiles import DEFAULT_PROFILES, PROFILES

from we_evaluation.episode import (
    EPISODE_MODES,
    EpisodeResult,
    EpisodeSettings,
    EpisodeSpec,
    make_filter_session,
    mode_filter_parameters,
    operator_profile,
    run_episode,
)
from we_evaluation.errors import EvaluationError
from we_evaluation.executors import Executor, make_executor

__all__ = [
    "ExperimentConfig",
    "ExperimentResult",
    "check_filter_parameters",
    "episode_specs",
    "ignored_filter_parameters",
    "run_experiment",
    "run_specs",
]


@dataclass(frozen=True)
class ExperimentConfig:
    """What to run.

    Attributes:
        modes: Filter modes (see :data:`EPISODE_MODES`), each run on every episode.
        episodes: Episodes per mode (>= 1).
        seed: Base seed (>= 0); episode ``i`` uses ``SeedSequence(seed, spawn_key=(i,))``.
        seeds: Several base seeds (each >= 0, distinct) instead of ``seed``: every mode runs
            episodes ``0 .. episodes-1`` of each, so a mode has ``episodes * len(seeds)``
            episodes, paired across modes by ``(seed, index)``. ``None``: ``(seed,)``.
        workers: Local worker processes (>= 1); 1 runs in this process. Unused with
            ``scheduler``.
        profiles: Operator profiles, assigned to episodes in turn (episode ``i`` gets
            ``profiles[i % len(profiles)]``), so every profile is equally represented.
        settings: Control rate, time limit, goal noise and filter parameters of every episode.
        record_index: The episode whose full traces are kept per mode (for plots and bags);
            ``None``: none.
        scheduler: Address of a Dask distributed scheduler to run the episodes on its cluster
            (:class:`~we_evaluation.executors.DaskExecutor`); ``None``: local processes.

    Raises:
        EvaluationError: a bad value (named), a filter parameter that no mode takes, or one that
            a mode's filter session refuses.
    """

    modes: tuple[str, ...]
    episodes: int
    seed: int = 0
    workers: int = 1
    profiles: tuple[str, ...] = tuple(DEFAULT_PROFILES)
    settings: EpisodeSettings = field(default_factory=EpisodeSettings)
    record_index: int | None = 0
    scheduler: str | None = None
    seeds: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        if not self.modes:
            raise EvaluationError("at least one mode is needed")
        unknown = [m for m in self.modes if m not in EPISODE_MODES]
        if unknown:
            raise EvaluationError(f"unknown mode(s) {unknown}; choose from {list(EPISODE_MODES)}")
        if len(set(self.modes)) != len(self.modes):
            raise EvaluationError(f"modes {list(self.modes)} name a mode twice")
        if not self.profiles:
            raise EvaluationError("at least one operator profile is needed")
        bad = [p for p in self.profiles if p not in PROFILES]
        if bad:
            raise EvaluationError(
                f"unknown operator profile(s) {bad}; choose from {list(PROFILES)}"
            )
        for name, low in (("episodes", 1), ("workers", 1), ("seed", 0), ("record_index", 0)):
            value = getattr(self, name)
            if name == "record_index" and value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise EvaluationError(f"{name}={value!r} must be an integer >= {low}")
        if self.seeds is not None and (
            not self.seeds
            or len(set(self.seeds)) != len(self.seeds)
            or any(isinstance(s, bool) or not isinstance(s, int) or s < 0 for s in self.seeds)
        ):
            raise EvaluationError(
                f"seeds={self.seeds!r} must be distinct integers >= 0 (at least one)"
            )
        if self.record_index is not None and self.record_index >= self.episodes:
            raise EvaluationError(
                f"record_index={self.record_index} must be below episodes={self.episodes}"
            )
        if self.scheduler is not None and not (
            isinstance(self.scheduler, str) and self.scheduler.strip()
        ):
            raise EvaluationError(f"scheduler={self.scheduler!r} must be a non-empty address")
        check_filter_parameters(self.modes, self.settings)
        for profile in self.profiles:  # an operator value the profile refuses: refused here
            operator_profile(profile, self.settings)
        for mode in self.modes:  # a bad value is refused here, not in a worker
            if mode != "autonomy":
                make_filter_session(mode, self.settings)

    @property
    def run_seeds(self) -> tuple[int, ...]:
        """The base seeds the experiment runs: ``seeds``, or ``(seed,)``."""
        return (self.seed,) if self.seeds is None else tuple(self.seeds)

    @property
    def executor(self) -> Executor:
        """The Dask cluster at ``scheduler``, else a local pool of ``workers`` processes."""
        return make_executor(self.workers, self.scheduler)


@dataclass(frozen=True)
class ExperimentResult:
    """Episode results per mode, in episode order, and the configuration that produced them."""

    config: ExperimentConfig
    episodes: dict[str, list[EpisodeResult]]
    wall_time: float = field(default=0.0, compare=False)

    def recorded(self, mode: str) -> EpisodeResult | None:
        """The episode of ``mode`` whose traces were kept (``None`` when it was not recorded)."""
        for result in self.episodes[mode]:
            if result.trace is not None:
                return result
        return None


def episode_specs(config: ExperimentConfig) -> list[EpisodeSpec]:
    """Every episode of the experiment, seed by seed and interleaved by index so that all modes
    advance together; only the first seed's ``record_index`` is recorded."""
    first = config.run_seeds[0]
    return [
        EpisodeSpec(
            mode=mode,
            index=i,
            seed=seed,
            profile=config.profiles[i % len(config.profiles)],
            settings=config.settings,
            record=i == config.record_index and seed == first,
        )
        for seed in config.run_seeds
        for i in range(config.episodes)
        for mode in config.modes
    ]


def check_filter_parameters(modes: Iterable[str], settings: EpisodeSettings) -> None:
    """Refuse a filter parameter of ``settings`` that none of ``modes`` takes.

    Raises:
        EvaluationError: names the parameter, the modes and the modes that would take it.
    """
    modes = tuple(modes)
    for name in settings.filter_overrides:
        if not any(name in mode_filter_parameters(m) for m in modes):
            takers = [m for m in EPISODE_MODES if name in mode_filter_parameters(m)]
            raise EvaluationError(
                f"filter parameter {name} is taken by none of the modes {', '.join(modes)} "
                f"(it applies to {', '.join(takers)})"
            )


def ignored_filter_parameters(
    modes: Iterable[str], settings: EpisodeSettings
) -> dict[str, tuple[str, ...]]:
    """Each filter parameter of ``settings`` that some of ``modes`` do not take, with those modes
    (they run with their own filter unchanged)."""
    ignored = {
        name: tuple(m for m in modes if name not in mode_filter_parameters(m))
        for name in settings.filter_overrides
    }
    return {name: ms for name, ms in ignored.items() if ms}


def run_specs(
    specs: Sequence[EpisodeSpec],
    executor: Executor,
    on_result: Callable[[EpisodeResult], None] | None = None,
    runner: Callable[[EpisodeSpec], EpisodeResult] = run_episode,
) -> list[EpisodeResult]:
    """The results of ``specs`` in their order, run by ``executor``; ``on_result`` is called as
    each episode finishes.

    Raises:
        EvaluationError: an episode failed; the message names it (mode, index, seed) and the cause.
    """
    return executor.map(partial(_guarded, runner), specs, on_result)


def run_experiment(
    config: ExperimentConfig,
    on_result: Callable[[EpisodeResult], None] | None = None,
    runner: Callable[[EpisodeSpec], EpisodeResult] = run_episode,
    executor: Executor | None = None,
) -> ExperimentResult:
    """Run every episode of ``config``; ``on_result`` is called as each one finishes.

    ``executor`` (default: ``config.executor``) changes where the episodes run, not their results.

    Raises:
        EvaluationError: an episode failed; the message names it (mode, index, seed) and the cause.
    """
    start = time.monotonic()
    specs = episode_specs(config)
    results: dict[str, list[EpisodeResult]] = {m: [] for m in config.modes}
    ran = run_specs(specs, config.executor if executor is None else executor, on_result, runner)
    for result in ran:  # in spec order: each mode's episodes by index
        results[result.mode].append(result)
    return ExperimentResult(config, results, wall_time=time.monotonic() - start)


def _guarded(runner: Callable[[EpisodeSpec], EpisodeResult], spec: EpisodeSpec) -> EpisodeResult:
    try:
        return runner(spec)
    except Exception as err:
        raise EvaluationError(
            f"episode {spec.mode} #{spec.index} (seed {spec.seed}, profile {spec.profile}) "
            f"failed: {type(err).__name__}: {err}"
        ) from err
