"""The seeds of one episode, derived once for the offline evaluation and the live nodes.

Episode ``index`` of a run with base seed ``seed`` draws everything random from
``SeedSequence(seed, spawn_key=(index,))``, spawned into three independent children: the scene
(sim_robot: the object's yaw, the arm's jitter), the planner's goal noise (robot_policy) and the
operator's stream (sim_operator). The mode takes no part, so episode ``index`` of every mode
meets the same scene, goal errors and operator; and ``we_eval --seed S`` and
``we_pipeline --seed S`` give their episode ``index`` the same ones.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["PLANNER_SEED_HIGH", "EpisodeSeeds", "episode_seeds"]

PLANNER_SEED_HIGH = 2**31 - 1
"""The planner's seed is drawn from ``[0, PLANNER_SEED_HIGH)`` (robot_policy's seed range)."""


@dataclass(frozen=True, slots=True)
class EpisodeSeeds:
    """The seeds of one episode.

    ``scene``: sim_robot's seed (``PandaSim.reset``), in ``[0, 2**32)``. ``planner``: the
    planner's goal-noise seed (``Planner.reset``), in ``[0, 2**31 - 1)``. ``operator``: the seed
    sequence of the operator's random stream (:meth:`operator_rng`).
    """

    scene: int
    planner: int
    operator: np.random.SeedSequence

    def operator_rng(self) -> np.random.Generator:
        """A new generator of the operator's stream (each call starts it from the beginning)."""
        return np.random.default_rng(self.operator)


def episode_seeds(seed: int, index: int) -> EpisodeSeeds:
    """The seeds of episode ``index`` (>= 0) of a run with base seed ``seed`` (>= 0).

    Raises:
        ValueError: ``seed`` or ``index`` is not an int >= 0 (the value named).
    """
    for name, value in (("seed", seed), ("index", index)):
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
            raise ValueError(f"episode_seeds: {name} must be an int >= 0, got {value!r}")
    root = np.random.SeedSequence(int(seed), spawn_key=(int(index),))
    scene, planner, operator = root.spawn(3)
    return EpisodeSeeds(
        scene=int(scene.generate_state(1, dtype=np.uint32)[0]),
        planner=int(np.random.default_rng(planner).integers(0, PLANNER_SEED_HIGH)),
        operator=operator,
    )
