"""Closed-loop evaluation: simulated operators, planner, filter and PyBullet arm (Table I).

Run it with the ``we_eval`` console script (:mod:`we_evaluation.cli`) or::

    from we_evaluation import ExperimentConfig, run_experiment, write_report

    if __name__ == "__main__":  # worker processes are spawned: guard the main module
        result = run_experiment(ExperimentConfig(modes=("we", "mda"), episodes=30, workers=2))
        write_report(result, "out/eval")
"""

from sim_operator import PROFILES, OperatorProfile, SimulatedOperator

from we_evaluation.episode import (
    EPISODE_MODES,
    EpisodeResult,
    EpisodeSettings,
    EpisodeSpec,
    run_episode,
)
from we_evaluation.errors import EvaluationError
from we_evaluation.experiment import ExperimentConfig, ExperimentResult, run_experiment
from we_evaluation.recorded_operator import RecordedOperator
from we_evaluation.report import write_report

__all__ = [
    "EPISODE_MODES",
    "PROFILES",
    "EpisodeResult",
    "EpisodeSettings",
    "EpisodeSpec",
    "EvaluationError",
    "ExperimentConfig",
    "ExperimentResult",
    "OperatorProfile",
    "RecordedOperator",
    "SimulatedOperator",
    "run_episode",
    "run_experiment",
    "write_report",
]
