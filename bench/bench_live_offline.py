"""Live against offline: the same modes, seeds and operator, over DDS and in the evaluation.

For each mode (default ``we mda passthrough``), ``we_pipeline --episodes N --mode M --seed S``
runs N live episodes (the simulated operator, robot_policy, we_filter and sim_robot as processes
over DDS, the nodes reset between episodes), and ``we_eval --modes ... --episodes N --seed S
--profiles careful --time-limit 60`` the same number offline (the sessions the nodes run, driven
in one process on the simulated clock): the live operator's profile (sim_operator's default,
``careful``) and sim_robot's time limit (60 s). Prints one JSON object per mode and source
(``"source": "live"`` / ``"offline"``) with the success rate, the mean duration of every episode
and of the successful ones, the outcomes, and the mean Eq. 7 and Eq. 8; then one ``compare``
line per mode with both side by side.

The nodes give live episode ``k`` the evaluation's seeds of episode ``k``
(``we_common.episode_seeds(S, k)``, one function for both: sim_robot's scene, robot_policy's goal
noise, sim_operator's random stream), so live episode ``k`` and offline episode ``k`` meet the same
scene; they still differ by message timing. The lines printed are per mode; ``--out`` keeps
both runs' summaries (live ``summary.json`` episodes, offline ``episodes.csv``) to compare
episode by episode.

``--quick``: one episode of ``we`` with a time limit of :data:`QUICK_TIME_LIMIT_S` live and
offline (it ends as a timeout before the task is done: the run checks that the script works, its
figures say little; about half a minute). The live runs take the episodes' simulated time at real
time (10 MDA timeouts are 10 minutes).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

PROFILE = "careful"  # sim_operator's default profile
TIME_LIMIT_S = 60.0  # sim_robot's time_limit_s (we_bringup's config/sim_robot.yaml)
QUICK_TIME_LIMIT_S = 5.0


def emit(**fields: object) -> None:
    print(json.dumps(fields), flush=True)


def _bin(name: str) -> str:
    return str(Path(sys.executable).parent / name)


def _mean(values: list[float]) -> float | None:
    values = [v for v in values if v is not None and not math.isnan(v)]
    return round(sum(values) / len(values), 3) if values else None


def figures(episodes: list[dict], duration_key: str) -> dict[str, object]:
    """Success rate, mean durations, outcomes and mean Eq. 7 / Eq. 8 of ``episodes``."""
    outcomes: dict[str, int] = {}
    for e in episodes:
        outcomes[e["outcome"]] = outcomes.get(e["outcome"], 0) + 1
    successes = [e for e in episodes if e["outcome"] == "success"]
    return {
        "episodes": len(episodes),
        "success_rate": round(len(successes) / len(episodes), 3) if episodes else None,
        "mean_duration_s": _mean([e[duration_key] for e in episodes]),
        "mean_success_duration_s": _mean([e[duration_key] for e in successes]),
        "outcomes": outcomes,
        "mean_cosine_distance_eq7": _mean([e["cosine_distance_eq7"] for e in episodes]),
        "mean_action_acceptance_eq8": _mean([e["action_acceptance_eq8"] for e in episodes]),
    }


def live(
    work: Path, mode: str, episodes: int, seed: int, timeout_s: float, time_limit_s: float
) -> dict | None:
    out = work / f"live_{mode}"
    argv = [_bin("we_pipeline"), "--episodes", str(episodes), "--mode", mode, "--seed", str(seed)]
    # No camera: the video is not needed here, and its renders are the simulation's largest cost
    argv += ["--out", str(out), "--no-scene-video", "--param", "sim_robot:camera_rate_hz:=0.0"]
    if time_limit_s != TIME_LIMIT_S:
        argv += ["--param", f"sim_robot:time_limit_s:={float(time_limit_s)!r}"]  # a double
    started = time.monotonic()
    try:
        result = subprocess.run(argv, capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        emit(name="live_offline", source="live", mode=mode, error=f"no end in {timeout_s:g} s")
        return None
    wall = time.monotonic() - started
    if result.returncode != 0 or not (out / "summary.json").is_file():
        tail = (result.stderr or result.stdout).strip().splitlines()[-3:]
        emit(name="live_offline", source="live", mode=mode, error=f"status {result.returncode}",
             tail=tail)  # fmt: skip
        return None
    summary = json.loads((out / "summary.json").read_text())
    ended = [e for e in summary["episodes"] if e["outcome"] != "running"]
    unanswered = sum(e.get("unanswered", 0) for e in ended)
    steps = sum(e.get("steps", 0) for e in ended)
    sim_log = (out / "logs" / "sim_robot.log").read_text(errors="replace")
    row = {
        **figures(ended, "duration_s"),
        "wall_s": round(wall, 1),
        "filter_steps": steps,
        "unanswered_human_twists": unanswered,
        "fell_behind_warnings": sim_log.count("fell "),
        "unpaired_human_in_bag": summary.get("unpaired_human"),
    }
    emit(name="live_offline", source="live", mode=mode, seed=seed, **row)
    return row


def offline(
    work: Path, modes: list[str], episodes: int, seed: int, time_limit_s: float
) -> dict[str, dict]:
    out = work / "offline"
    argv = [_bin("we_eval"), "--modes", *modes, "--episodes", str(episodes), "--seed", str(seed)]
    argv += ["--profiles", PROFILE, "--time-limit", f"{time_limit_s:g}"]
    argv += ["--out", str(out), "--no-bags", "--no-plots", "--quiet"]
    started = time.monotonic()
    result = subprocess.run(argv, capture_output=True, text=True)
    wall = time.monotonic() - started
    if result.returncode != 0:
        emit(name="live_offline", source="offline", error=result.stderr.strip()[-500:])
        return {}
    summary = json.loads((out / "summary.json").read_text())
    rows = {}
    for mode in modes:
        mine = [e for e in summary["episodes"] if e["mode"] == mode]
        rows[mode] = {**figures(mine, "duration"), "wall_s": round(wall, 1)}
        emit(name="live_offline", source="offline", mode=mode, seed=seed, **rows[mode])
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--modes", nargs="+", default=["we", "mda", "passthrough"])
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--quick",
        action="store_true",
        help=f"one episode of we, time limit {QUICK_TIME_LIMIT_S:g} s",
    )
    parser.add_argument("--out", type=Path, default=None, help="keep the runs here")
    args = parser.parse_args()
    modes, episodes = (["we"], 1) if args.quick else (args.modes, args.episodes)
    limit = QUICK_TIME_LIMIT_S if args.quick else TIME_LIMIT_S
    if episodes < 1:
        parser.error("--episodes must be >= 1")
    with tempfile.TemporaryDirectory(prefix="bench_live_offline_") as tmp:
        work = args.out or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        load = round(os.getloadavg()[0], 2)
        offline_rows = offline(work, modes, episodes, args.seed, limit)
        live_rows = {}
        for mode in modes:
            # each episode at most the time limit at real time, plus start and resets; a loaded
            # machine runs the simulation slower than real time
            budget = 120.0 + episodes * limit * 4.0
            live_rows[mode] = live(work, mode, episodes, args.seed, budget, limit)
        keys = ("success_rate", "mean_duration_s", "mean_success_duration_s",
                "mean_cosine_distance_eq7", "mean_action_acceptance_eq8")  # fmt: skip
        for mode in modes:
            row_live, row_off = live_rows.get(mode), offline_rows.get(mode)
            emit(
                name="live_offline.compare",
                mode=mode,
                episodes=episodes,
                seed=args.seed,
                time_limit_s=limit,
                **{f"{k}_live": (row_live or {}).get(k) for k in keys},
                **{f"{k}_offline": (row_off or {}).get(k) for k in keys},
                load_1min_at_start=load,
                cores=os.cpu_count(),
            )
    return 0 if offline_rows and all(live_rows.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
