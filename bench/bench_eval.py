"""Benchmark of the closed-loop evaluation (``we_eval``): episodes per minute and worker scaling.

Prints one JSON object per line, each with a ``name``:

* ``eval.throughput``: for 1 and for 2 worker processes, the same sample of episodes (every mode,
  ``SAMPLE`` episodes each, the default settings of ``we_eval``: 30 Hz control, 90 s limit):
  wall time, episodes per minute, and episodes per minute per worker;
* ``eval.scaling``: speed-up of 2 workers over 1 and the parallel efficiency;
* ``eval.full_run``: the projected wall time of the default experiment (seven modes × 30 episodes,
  2 workers) from the 2-worker throughput, against the goal of 10 minutes. With ``--full`` the
  full experiment is run and timed instead of projected.

The sample holds every mode and profile in the experiment's proportions, so its throughput is
that of the full run (failed episodes, which run to the time limit, included). The machine is
shared: numbers vary with its load, which is printed alongside. A missed goal is reported with
``"pass": false``; the exit status is 0 unless an episode fails to run.

``--quick`` (seconds, for the test): one episode of each of :data:`QUICK_MODES` with a 5 s time
limit; its lines say ``"quick": true`` and its projection is not judged (``"pass": null``).
"""

from __future__ import annotations

import json
import os
import sys
import time

from we_evaluation.cli import DEFAULT_EPISODES
from we_evaluation.episode import EPISODE_MODES, EpisodeSettings
from we_evaluation.experiment import ExperimentConfig, run_experiment

SAMPLE = 3  # episodes per mode in the throughput sample (one per operator profile)
GOAL_S = 600.0  # seven modes at 30 episodes within 10 minutes on this 2-core machine
QUICK_MODES = ("we", "passthrough")
QUICK_SETTINGS = EpisodeSettings(time_limit=5.0)


def _run(
    episodes: int,
    workers: int,
    modes: tuple[str, ...] = EPISODE_MODES,
    settings: EpisodeSettings | None = None,
) -> tuple[float, int]:
    config = ExperimentConfig(
        modes=modes, episodes=episodes, seed=0, workers=workers,
        settings=settings or EpisodeSettings(),
    )  # fmt: skip
    start = time.monotonic()
    result = run_experiment(config)
    wall = time.monotonic() - start
    return wall, sum(len(rs) for rs in result.episodes.values())


def _load() -> float:
    return round(os.getloadavg()[0], 2)


def main(argv: list[str]) -> int:
    full = "--full" in argv
    quick = "--quick" in argv
    sample = (1, QUICK_MODES, QUICK_SETTINGS) if quick else (SAMPLE, EPISODE_MODES, None)
    tag = {"quick": True} if quick else {}
    rates = {}
    for workers in (1, 2):
        wall, n = _run(sample[0], workers, sample[1], sample[2])
        rates[workers] = n / wall * 60.0
        print(json.dumps({
            "name": "eval.throughput", **tag, "workers": workers, "episodes": n,
            "wall_s": round(wall, 2), "episodes_per_min": round(rates[workers], 1),
            "episodes_per_min_per_worker": round(rates[workers] / workers, 1),
            "load_avg_1min": _load(),
        }), flush=True)  # fmt: skip
    speedup = rates[2] / rates[1]
    print(json.dumps({"name": "eval.scaling", **tag, "speedup_2_vs_1": round(speedup, 2),
                      "efficiency": round(speedup / 2.0, 2), "cpus": os.cpu_count()}),
          flush=True)  # fmt: skip
    total = len(EPISODE_MODES) * DEFAULT_EPISODES
    if full and not quick:
        wall, _ = _run(DEFAULT_EPISODES, 2)
        record = {"name": "eval.full_run", "measured": True, "wall_s": round(wall, 1)}
    else:
        wall = total / rates[2] * 60.0
        record = {"name": "eval.full_run", "measured": False, "projected_s": round(wall, 1)}
    record.update({**tag, "modes": len(EPISODE_MODES), "episodes_per_mode": DEFAULT_EPISODES,
                   "workers": 2, "goal_s": GOAL_S, "pass": None if quick else wall <= GOAL_S,
                   "load_avg_1min": _load()})  # fmt: skip
    print(json.dumps(record), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
