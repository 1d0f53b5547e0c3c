"""Benchmark of the PyBullet stand-in arm under the autonomous planner (DIRECT mode, 240 Hz).

Prints one JSON object per line, each with a ``name``:

* ``sim.real_time_factor``: simulated seconds per wall-clock second of whole pick-and-place
  episodes of the planner alone, as the evaluation runs them (``we_evaluation`` mode
  ``autonomy``: the planner and arm sessions, 4 physics steps per 60 Hz control tick, task
  monitor, observation; the simulator's construction excluded) with exact goals; goal >= 20;
* ``sim.control_tick``: one control tick (``PandaSim.command`` + ``PandaSim.step``), median and
  90th percentile (µs), and its physics share (``p.stepSimulation``);
* ``sim.planner_step``: one ``Planner.step``, median and 90th percentile (µs);
* ``sim.reset``: one ``PandaSim.reset`` (ms);
* ``sim.camera``: one headless 160 x 120 TinyRenderer image (ms);
* ``sim.policy_success.exact`` and ``sim.policy_success.noise_2cm``: how often the planner alone
  (``we_evaluation`` mode ``autonomy`` at 60 Hz) completes the task within 60 s of simulated time
  with exact goals and with the +-2 cm goal noise, over ``--seeds`` episodes (episode ``i`` of
  base seed 0: its scene and goal errors; the gap the operator fills), with the failure reasons.

The machine may be shared: the real-time factor is the best of ``--repeats`` runs, reported both
against the wall clock (``value``, judged against the goal) and against this process's CPU time
(``cpu_value``, what an unshared core gives), with the 1-minute load average. Set
``OPENBLAS_NUM_THREADS=1`` for the steadiest figures (the simulator avoids LAPACK already).
Missed goals are reported with ``"pass": false``; the exit status is 0 unless something crashed.
``--quick`` runs one episode, one repeat, one seed per success rate and 3 resets (seconds).
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import json
import os
import time

import numpy as np
import pybullet as p
from robot_policy import Planner, PlannerConfig
from sim_robot import PandaSim, SimConfig
from we_evaluation.episode import ClosedLoop, EpisodeResult, EpisodeSettings, EpisodeSpec

#: The planner alone at the simulator's default control rate, 60 s of simulated time.
SETTINGS = EpisodeSettings(control_rate=60.0, time_limit=60.0)


def emit(**fields: object) -> None:
    print(json.dumps(fields), flush=True)


def _percentiles_us(samples: list[float]) -> dict[str, float]:
    values = np.asarray(samples) * 1e6
    return {
        "median_us": round(float(np.median(values)), 1),
        "p90_us": round(float(np.percentile(values, 90)), 1),
    }


def planner_alone(index: int, goal_noise: float) -> tuple[EpisodeResult, float, float]:
    """Episode ``index`` of the evaluation's mode ``autonomy``, with the wall-clock and CPU
    seconds of its run (the simulator's construction, about 0.3 s, excluded)."""
    settings = dataclasses.replace(SETTINGS, goal_noise=goal_noise)
    loop = ClosedLoop(EpisodeSpec("autonomy", index, 0, "careful", settings))
    try:
        wall, cpu = time.perf_counter(), time.process_time()
        result = loop.run()
        return result, time.perf_counter() - wall, time.process_time() - cpu
    finally:
        loop.close()


def real_time_factor(sim: PandaSim, episodes: int, repeats: int) -> None:
    best_wall = best_cpu = 0.0
    for _ in range(repeats):
        runs = [planner_alone(index, 0.0) for index in range(episodes)]
        simulated = sum(result.duration for result, _, _ in runs)
        best_wall = max(best_wall, simulated / sum(wall for _, wall, _ in runs))
        best_cpu = max(best_cpu, simulated / sum(cpu for _, _, cpu in runs))
    # cpu_value: simulated time per second of this process's own CPU time, what an unshared
    # core would give; value (wall clock) is the one the goal is judged on.
    emit(name="sim.real_time_factor", value=round(best_wall, 1), cpu_value=round(best_cpu, 1),
         unit="x", goal=">= 20", episodes=episodes, physics_hz=sim.config.physics_hz,
         control_hz=sim.config.control_hz, load_average_1min=round(os.getloadavg()[0], 2),
         **{"pass": best_wall >= 20.0})  # fmt: skip


def tick_costs(sim: PandaSim, seeds: int = 3) -> None:
    planner = Planner(PlannerConfig(goal_noise=0.0))
    ticks, plans, physics = [], [], []
    stepper = p.stepSimulation

    def timed_step(*args, **kwargs):
        start = time.perf_counter()
        result = stepper(*args, **kwargs)
        physics.append(time.perf_counter() - start)
        return result

    for seed in range(seeds):
        obs = sim.reset(seed)
        planner.reset(seed)
        while not sim.status.done:
            start = time.perf_counter()
            out = planner.step(
                obs.sim_time, obs.ee_position, obs.ee_orientation, obs.gripper_opening
            )
            plans.append(time.perf_counter() - start)
            start = time.perf_counter()
            sim.command(out.action[:6], out.action[6])
            obs = sim.step()
            ticks.append(time.perf_counter() - start)
    # Physics alone, measured separately so the wrapper's overhead is not in the tick figure.
    p.stepSimulation = timed_step
    try:
        obs = sim.reset(0)
        planner.reset(0)
        while not sim.status.done:
            out = planner.step(
                obs.sim_time, obs.ee_position, obs.ee_orientation, obs.gripper_opening
            )
            sim.command(out.action[:6], out.action[6])
            obs = sim.step()
    finally:
        p.stepSimulation = stepper
    physics_per_tick = float(np.median(physics)) * sim.config.steps_per_tick
    emit(name="sim.control_tick", ticks=len(ticks), **_percentiles_us(ticks),
         physics_median_us=round(physics_per_tick * 1e6, 1),
         physics_share=round(physics_per_tick / float(np.median(ticks)), 2))  # fmt: skip
    emit(name="sim.planner_step", steps=len(plans), **_percentiles_us(plans))


def reset_and_camera(sim: PandaSim, seeds: int = 20) -> None:
    resets, images = [], []
    for seed in range(seeds):
        start = time.perf_counter()
        sim.reset(seed)
        resets.append(time.perf_counter() - start)
        start = time.perf_counter()
        sim.render_camera()
        images.append(time.perf_counter() - start)
    emit(name="sim.reset", median_ms=round(float(np.median(resets)) * 1e3, 2))
    emit(name="sim.camera", median_ms=round(float(np.median(images)) * 1e3, 2),
         width=sim.config.camera.width, height=sim.config.camera.height)  # fmt: skip


def success_rates(seeds: int) -> None:
    for label, noise in (("exact", 0.0), ("noise_2cm", 0.02)):
        episodes = [planner_alone(index, noise)[0] for index in range(seeds)]
        successes = [e for e in episodes if e.success]
        reasons = collections.Counter(e.failure_reason for e in episodes if not e.success)
        emit(name=f"sim.policy_success.{label}", goal_noise_m=noise, seeds=seeds,
             successes=len(successes), rate=round(len(successes) / seeds, 3),
             failures=dict(reasons),
             median_completion_s=round(float(np.median([e.completion_time for e in successes])), 2)
             if successes else None)  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=5, help="episodes per real-time run")
    parser.add_argument("--repeats", type=int, default=3, help="real-time runs (best counts)")
    parser.add_argument("--seeds", type=int, default=50, help="seeds per success-rate figure")
    parser.add_argument("--quick", action="store_true", help="tiny sizes (seconds)")
    args = parser.parse_args()
    if args.quick:
        args.episodes, args.repeats, args.seeds = 1, 1, 1
    with PandaSim(SimConfig()) as sim:
        real_time_factor(sim, args.episodes, args.repeats)
        tick_costs(sim, 1 if args.quick else 3)
        reset_and_camera(sim, 3 if args.quick else 20)
        success_rates(args.seeds)


if __name__ == "__main__":
    main()
