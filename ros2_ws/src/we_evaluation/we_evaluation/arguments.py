"""The command-line arguments that ``we_eval`` and ``we_sweep`` share, and their checks.

Both commands take the modes, the episodes and where they run (``--workers`` local processes or
``--scheduler`` a Dask cluster), the episode settings (operator profiles, control rate, time limit,
goal noise, the 7-D filter, the output limiter) and the filter parameters: ``--m-r`` and ``--m-h``
one value each, ``--tolerance`` (or ``--tolerance-per-second``) and ``--e-bound`` one value in
``we_eval``, a grid axis in ``we_sweep``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, TypeVar

from sim_operator.profiles import DEFAULT_PROFILES, PROFILES

from we_evaluation.episode import EPISODE_MODES, EpisodeResult, EpisodeSettings
from we_evaluation.errors import EvaluationError
from we_evaluation.progress import ProgressBar

T = TypeVar("T")

#: ``--modes`` by default: every mode but the solver variants of ``we_numeric``
#: (``we_numeric_eps*``, ``we_numeric_tc*``: the solver comparison, slow), which are named.
DEFAULT_MODES: tuple[str, ...] = tuple(m for m in EPISODE_MODES if not m.startswith("we_numeric_"))

__all__ = [
    "add_filter_arguments",
    "add_run_arguments",
    "check_out",
    "finite_float",
    "flatten",
    "int_at_least",
    "names",
    "non_negative_float",
    "note_ignored",
    "positive_float",
    "run_command",
    "settings_from",
    "workers_of",
]


def int_at_least(low: int):
    """An argparse type: an integer >= ``low``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError as err:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from err
        if value < low:
            raise argparse.ArgumentTypeError(f"{value} must be >= {low}")
        return value

    return parse


def _finite(text: str, low: float | None = None, *, strict: bool = False) -> float:
    try:
        value = float(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from err
    bound = "" if low is None else f" {'>' if strict else '>='} {low:g}"
    if not math.isfinite(value) or (low is not None and (value <= low if strict else value < low)):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number{bound}")
    return value


def finite_float(text: str) -> float:
    """An argparse type: a finite number (its range is the filter session's to check)."""
    return _finite(text)


def positive_float(text: str) -> float:
    """An argparse type: a finite number > 0."""
    return _finite(text, 0.0, strict=True)


def non_negative_float(text: str) -> float:
    """An argparse type: a finite number >= 0."""
    return _finite(text, 0.0)


def names(kind: str, allowed: Sequence[str]):
    """An argparse type: ``a,b`` or ``a`` (with ``nargs="+"`` also ``a b``) of the allowed names."""

    def parse(text: str) -> list[str]:
        found = [n.strip() for n in text.split(",") if n.strip()]
        if not found:
            raise argparse.ArgumentTypeError(f"empty {kind} list {text!r}")
        for name in found:
            if name not in allowed:
                raise argparse.ArgumentTypeError(
                    f"unknown {kind} {name!r}; choose from {', '.join(allowed)}"
                )
        return found

    return parse


def flatten(groups: list[list[str]]) -> tuple[str, ...]:
    """The names of ``nargs="+"`` arguments of :func:`names` type, in order."""
    return tuple(name for group in groups for name in group)


def add_run_arguments(parser: argparse.ArgumentParser, *, episodes: int, what: str) -> None:
    """``--modes``, ``--episodes`` (default ``episodes``, per ``what``), ``--seed``, ``--workers``,
    ``--scheduler``, ``--out``, ``--profiles``, the episode settings, ``--m-r``, ``--m-h`` and
    ``--quiet``."""
    defaults = EpisodeSettings()
    parser.add_argument(
        "--modes",
        nargs="+",
        type=names("mode", EPISODE_MODES),
        default=[list(DEFAULT_MODES)],
        help="filter modes, space- or comma-separated, of "
        f"{', '.join(EPISODE_MODES)} (default: {', '.join(DEFAULT_MODES)})",
    )
    parser.add_argument(
        "--episodes",
        type=int_at_least(1),
        default=episodes,
        help=f"episodes per {what} (default {episodes})",
    )
    parser.add_argument("--seed", type=int_at_least(0), default=0, help="base seed (default 0)")
    parser.add_argument(
        "--seeds",
        nargs="+",
        type=int_at_least(0),
        default=None,
        help="several base seeds instead of --seed (e.g. --seeds 0 1 2): every mode runs the "
        "episodes of each; episodes pair across modes by (seed, index)",
    )
    parser.add_argument(
        "--workers",
        type=int_at_least(1),
        default=None,
        help="local worker processes (default: the number of CPUs)",
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="run the episodes on the Dask distributed cluster whose scheduler is at ADDRESS "
        "(e.g. tcp://10.0.0.5:8786) instead of local processes; its workers need this project "
        "installed. Results are the same for the same seed",
    )
    parser.add_argument("--out", type=Path, required=True, help="output directory")
    parser.add_argument(
        "--profiles",
        nargs="+",
        type=names("operator profile", tuple(PROFILES)),
        default=[list(DEFAULT_PROFILES)],
        help="operator profiles, assigned to episodes in turn (default, Table I's: "
        f"{', '.join(DEFAULT_PROFILES)}; also: "
        f"{', '.join(p for p in PROFILES if p not in DEFAULT_PROFILES)})",
    )
    parser.add_argument(
        "--control-rate",
        type=positive_float,
        default=defaults.control_rate,
        help="control rate in Hz; must divide the 240 Hz physics "
        f"(default {defaults.control_rate:g})",
    )
    parser.add_argument(
        "--time-limit",
        type=positive_float,
        default=defaults.time_limit,
        help=f"simulated seconds before an episode fails (default {defaults.time_limit:g})",
    )
    parser.add_argument(
        "--goal-noise",
        type=non_negative_float,
        default=defaults.goal_noise,
        help=f"planner's goal error bound in m, uniform per axis (default {defaults.goal_noise:g})",
    )
    parser.add_argument(
        "--whole-action",
        action="store_true",
        help="filter the 7-D action (twist and gripper) as one vector, as in the paper: one 7-DOF "
        "filter in the we_filter session instead of its separate twist and gripper channels",
    )
    parser.add_argument(
        "--limiter",
        action="store_true",
        help="apply the we_filter node's output limiter (max_linear_accel, max_angular_accel at "
        "the node's defaults) after every filter; without it (the default) the run is Table I, "
        "the paper's filter alone. Write it to its own --out: it is a different experiment",
    )
    parser.add_argument(
        "--m-r",
        type=finite_float,
        default=None,
        help="robot mass m_R (kg) of the filters' impact model, for every mode that takes it "
        "(default: the filter node's)",
    )
    parser.add_argument(
        "--m-h",
        type=finite_float,
        default=None,
        help="human mass m_H (kg) of the impact model, for every mode that takes it "
        "(default: the filter node's)",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def add_filter_arguments(parser: argparse.ArgumentParser, *, grid: bool) -> None:
    """``--tolerance`` or ``--tolerance-per-second``, and ``--e-bound``: one value each, or with
    ``grid`` one or more (the axes of a sweep)."""
    nargs = "+" if grid else None
    many = " (one or more: a grid axis)" if grid else ""
    tolerance = parser.add_mutually_exclusive_group()
    tolerance.add_argument(
        "--tolerance",
        nargs=nargs,
        type=finite_float,
        default=None,
        help=f"tolerance tol of Eq. 2 (m/s, rad/s) for every mode that takes it{many} "
        "(default: the filter node's)",
    )
    tolerance.add_argument(
        "--tolerance-per-second",
        nargs=nargs,
        type=finite_float,
        default=None,
        metavar="TOL_RATE",
        help="the tolerance per second of control, tol x control rate (m/s^2, rad/s^2): tol = "
        f"TOL_RATE / --control-rate, so that results do not depend on the rate{many}",
    )
    parser.add_argument(
        "--e-bound",
        nargs=nargs,
        type=finite_float,
        default=None,
        help=f"bound e_b on the coefficient of restitution (Eq. 2) for every mode that takes it"
        f"{many} (default: the filter node's)",
    )


def check_out(parser: argparse.ArgumentParser, out: Path) -> None:
    """Refuse (``parser.error``) an ``--out`` that is a file or lies in an unwritable folder."""
    if out.exists() and not out.is_dir():
        parser.error(f"--out {str(out)!r} exists and is not a directory")
    parent = out if out.exists() else next((p for p in out.parents if p.exists()), Path("."))
    if not os.access(parent, os.W_OK):
        parser.error(f"--out {str(out)!r}: {str(parent)!r} is not writable")


def settings_from(args: argparse.Namespace, **values: Any) -> EpisodeSettings:
    """The episode settings of the parsed ``args`` (:func:`add_run_arguments`), with ``values``
    (other :class:`EpisodeSettings` fields) on top.

    Raises:
        EvaluationError: a setting is refused.
    """
    return EpisodeSettings(
        control_rate=args.control_rate,
        time_limit=args.time_limit,
        goal_noise=args.goal_noise,
        whole_action=args.whole_action,
        output_limiter=args.limiter,
        m_r=args.m_r,
        m_h=args.m_h,
        **values,
    )


def workers_of(parser: argparse.ArgumentParser, args: argparse.Namespace) -> int:
    """``--workers``, refused beside ``--scheduler`` (the cluster's workers run the episodes)."""
    if args.scheduler is not None and args.workers is not None:
        parser.error("--workers and --scheduler exclude each other: the cluster's workers run it")
    return args.workers or os.cpu_count() or 1


def note_ignored(prog: str, ignored: Mapping[str, Sequence[str]]) -> None:
    """Say once per filter parameter which modes ignore it (their filters do not take it)."""
    for name, modes in ignored.items():
        print(
            f"{prog}: note: {name} is ignored for mode{'s' if len(modes) > 1 else ''} "
            f"{', '.join(modes)} (not a parameter of {'their' if len(modes) > 1 else 'its'} "
            "filter)",
            file=sys.stderr,
        )


def run_command(
    prog: str,
    total: int,
    quiet: bool,
    run: Callable[[Callable[[EpisodeResult], None]], T],
    finish: Callable[[T], None],
) -> int:
    """A command's run: ``run(on_result)`` with a progress bar of ``total`` episodes (none when
    ``quiet``), then ``finish(result)`` (writing the outputs). Returns the exit code: 0, 1 after an
    :class:`EvaluationError` (printed), 130 when interrupted during the run (nothing written)."""
    bar = None if quiet else ProgressBar(total, label=prog)

    def on_result(result: EpisodeResult) -> None:
        if bar is not None:
            bar.advance(f"{result.mode} #{result.index} {result.outcome}")

    try:
        try:
            result = run(on_result)
        except KeyboardInterrupt:
            print(f"\n{prog}: interrupted, nothing written", file=sys.stderr)
            return 130
        finally:
            if bar is not None:
                bar.close()
        finish(result)
    except EvaluationError as err:
        print(f"{prog}: error: {err}", file=sys.stderr)
        return 1
    return 0
