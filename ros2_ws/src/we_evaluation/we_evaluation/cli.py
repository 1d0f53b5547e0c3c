"""``we_eval``: the closed-loop evaluation of every filter mode (the paper's Table I in simulation).

Example::

    we_eval --modes we mda --episodes 30 --seed 0 --workers 2 --out out/eval
    we_eval --limiter --out out/eval_limiter    # the same with the node's output limiter on
    we_eval --modes we mda --tolerance 0.02 --e-bound 2 --out out/eval_bounds
    we_eval --scheduler tcp://10.0.0.5:8786 --episodes 300 --out out/eval_cluster

writes ``summary.json``, ``table.md``, the PNG plots and one mcap bag per mode into ``--out`` and
prints the table.

``--m-r``, ``--m-h``, ``--e-bound`` and ``--tolerance`` (or ``--tolerance-per-second``, ``tol``
times the control rate) set the filter parameter for every mode whose filter takes it; the others
run unchanged and the command says so once per parameter. A parameter that no selected mode takes is
refused, and so is a value the filter session refuses. ``--scheduler ADDRESS`` runs the episodes on
a Dask distributed cluster (:mod:`we_evaluation.executors`) instead of ``--workers`` local
processes, with the same results for the same seed. ``we_sweep`` (:mod:`we_evaluation.sweep`) runs
a grid of these bounds.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from functools import partial
from pathlib import Path

from we_evaluation.arguments import (
    add_filter_arguments,
    add_run_arguments,
    check_out,
    flatten,
    note_ignored,
    run_command,
    settings_from,
    workers_of,
)
from we_evaluation.errors import EvaluationError
from we_evaluation.experiment import ExperimentConfig, ignored_filter_parameters, run_experiment

__all__ = ["build_parser", "main"]

#: Default size: at this many episodes the modes we, mda, ocip_robot, mig, passthrough and autonomy
#: finish within 10 minutes on 2 cores (bench/bench_eval.py measures it).
DEFAULT_EPISODES = 30


def build_parser() -> argparse.ArgumentParser:
    """The ``we_eval`` argument parser."""
    parser = argparse.ArgumentParser(
        prog="we_eval",
        description=(
            "Closed-loop evaluation of the shared-control filters: simulated operator, planner, "
            "filter and PyBullet arm; writes summary.json, table.md (the paper's Table I), plots "
            "and one mcap bag per mode."
        ),
    )
    add_run_arguments(parser, episodes=DEFAULT_EPISODES, what="mode")
    add_filter_arguments(parser, grid=False)
    parser.add_argument(
        "--operator-bag",
        type=Path,
        default=None,
        help="take the operator's input (human_twist, human_gripper) from this rosbag2 "
        "instead of the simulated operator",
    )
    parser.add_argument(
        "--adaptive",
        action="store_true",
        help="the simulated operator adapts after sustained rejection (seen as the arm not "
        "following): it yields near a sub-goal, backs out and retries farther away. Without it "
        "(the default) the operator never adapts. Write it to its own --out",
    )
    parser.add_argument("--no-bags", action="store_true", help="do not write the mcap bags")
    parser.add_argument("--no-plots", action="store_true", help="do not draw the PNG plots")
    parser.add_argument(
        "--no-episode-list",
        action="store_true",
        help="leave the per-episode list out of summary.json (it stays in episodes.csv)",
    )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``we_eval``; returns the process exit code (2 for bad arguments)."""
    from we_evaluation.provenance import provenance
    from we_evaluation.report import write_report

    parser = build_parser()
    args = parser.parse_args(argv)
    started = provenance(None if argv is None else [parser.prog, *argv])
    check_out(parser, args.out)
    if args.operator_bag is not None and not args.operator_bag.exists():
        parser.error(f"--operator-bag {str(args.operator_bag)!r} does not exist")
    workers = workers_of(parser, args)
    try:
        settings = settings_from(
            args,
            operator_bag=None if args.operator_bag is None else str(args.operator_bag),
            tolerance=args.tolerance,
            tolerance_per_second=args.tolerance_per_second,
            e_bound=args.e_bound,
            adaptive=args.adaptive,
        )
        config = ExperimentConfig(
            modes=flatten(args.modes),
            episodes=args.episodes,
            seed=args.seed,
            seeds=None if args.seeds is None else tuple(args.seeds),
            workers=workers,
            profiles=flatten(args.profiles),
            settings=settings,
            scheduler=args.scheduler,
        )
    except EvaluationError as err:
        parser.error(str(err))
    note_ignored(parser.prog, ignored_filter_parameters(config.modes, settings))

    def finish(result) -> None:
        written = write_report(
            result,
            args.out,
            plots=not args.no_plots,
            bags=not args.no_bags,
            provenance=started,
            episode_list=not args.no_episode_list,
        )
        print(written.table_text)
        print(f"we_eval: wrote {', '.join(sorted(p.name for p in written.paths))} to {args.out}")

    total = len(config.modes) * config.episodes * len(config.run_seeds)
    run = partial(run_experiment, config)
    return run_command(parser.prog, total, args.quiet, lambda on: run(on_result=on), finish)


if __name__ == "__main__":
    sys.exit(main())
