"""``we_demo``: every filter mode on the paper's scripted scenarios, with metrics and plots.

``we_demo --out DIR`` runs each mode of :data:`we_filter.factory.MODES` on each scenario of
:mod:`we_evaluation.scenarios`, prints per scenario and mode the action acceptance (Eq. 8, the
paper's acceptance ratio: share of steps with ``u_H·u_con > 0``), the per-DOF acceptance (Eq. 5
flags, share of DOF-steps flagged accepted, idle steps left out) and the cosine distance (Eq. 7),
and writes into DIR:

* ``<scenario>_commands.png``: Fig. 5-style ``u_H`` against ``u_con`` per DOF, every mode;
* ``<scenario>_we_effort.png``: Fig. 6-style ``W_c`` and ``e_c`` of the WE-Filter;
* ``metrics.csv``: one row per scenario and mode.

Exit status 0 on success, 1 when the output cannot be written or a parameter is refused by a
filter, 2 on bad command-line arguments (argparse).
"""

from __future__ import annotations

import argparse
import csv
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from we_filter.errors import WEFilterError
from we_filter.factory import MODES, make_filter

from we_evaluation.arguments import positive_float
from we_evaluation.errors import EvaluationError
from we_evaluation.metrics import action_acceptance, mean_cosine_distance, per_dof_acceptance
from we_evaluation.plots import plot_commands, plot_effort_restitution, save_png
from we_evaluation.scenarios import (
    DOF_LABELS,
    Scenario,
    Trace,
    make_scenario,
    run_filter,
    scenario_names,
)

__all__ = ["DemoRow", "main", "run_demo"]

#: The columns of ``metrics.csv`` after scenario and mode: the :class:`DemoRow` metrics.
_METRICS = ("action_acceptance_eq8", "per_dof_acceptance_eq5", "cosine_distance_eq7")


@dataclass(frozen=True)
class DemoRow:
    """Metrics of one mode on one scenario (:mod:`we_evaluation.metrics`)."""

    scenario: str
    mode: str
    action_acceptance_eq8: float
    per_dof_acceptance_eq5: float
    cosine_distance_eq7: float


def _csv_list(allowed: Sequence[str], what: str):
    def parse(text: str) -> tuple[str, ...]:
        items = tuple(x.strip() for x in text.split(",") if x.strip())
        bad = [x for x in items if x not in allowed]
        if not items or bad:
            raise argparse.ArgumentTypeError(
                f"unknown {what} {', '.join(bad) or '(none given)'}; "
                f"choose from {', '.join(allowed)}"
            )
        return items

    return parse


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="we_demo",
        description="Run every shared-control filter mode on scripted scenarios from the "
        "WE-Filter paper; print action acceptance (Eq. 8), per-DOF acceptance (Eq. 5 flags) "
        "and cosine distance (Eq. 7); "
        "write Fig. 5/6-style PNGs.",
    )
    p.add_argument("--out", required=True, type=Path, help="output folder for PNGs and metrics.csv")
    p.add_argument(
        "--modes",
        type=_csv_list(MODES, "mode"),
        default=MODES,
        help=f"comma-separated modes (default: {','.join(MODES)})",
    )
    p.add_argument(
        "--scenarios",
        type=_csv_list(scenario_names(), "scenario"),
        default=scenario_names(),
        help=f"comma-separated scenarios (default: {','.join(scenario_names())})",
    )
    p.add_argument(
        "--rate", type=positive_float, default=30.0, help="control rate in Hz (default 30)"
    )
    p.add_argument(
        "--duration", type=positive_float, default=3.0, help="scenario length in s (default 3)"
    )
    p.add_argument(
        "--tolerance",
        type=float,
        default=None,
        help="WE-Filter tolerance tol (m/s, rad/s); default: the library default",
    )
    return p


def _run_modes(
    scenario: Scenario, modes: Sequence[str], tolerance: float | None
) -> dict[str, Trace]:
    traces = {}
    for mode in modes:
        params = {} if tolerance is None or mode != "we" else {"tolerance": tolerance}
        try:
            filt = make_filter(mode, dof=7, **params)
        except WEFilterError as err:
            raise EvaluationError(f"filter mode {mode!r} refused {params}: {err}") from err
        traces[mode] = run_filter(filt, scenario.u_h, scenario.u_r, scenario.grad)
    return traces


def run_demo(
    out: Path,
    *,
    modes: Sequence[str] = MODES,
    scenarios: Sequence[str] | None = None,
    rate_hz: float = 30.0,
    duration_s: float = 3.0,
    tolerance: float | None = None,
) -> list[DemoRow]:
    """Run the demo, write the plots and metrics.csv into ``out``; return the metrics rows."""
    rows: list[DemoRow] = []
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise EvaluationError(f"cannot create output folder {str(out)!r}: {err}") from err
    for name in scenarios or scenario_names():
        scenario = make_scenario(name, rate_hz=rate_hz, duration_s=duration_s)
        traces = _run_modes(scenario, modes, tolerance)
        for mode, tr in traces.items():
            rows.append(
                DemoRow(
                    name,
                    mode,
                    action_acceptance(scenario.u_h, tr.u_con),
                    per_dof_acceptance(tr.accepted, scenario.u_h),
                    mean_cosine_distance(scenario.u_h, tr.u_con),
                )
            )
        fig = plot_commands(
            scenario.t,
            scenario.u_h,
            {m: tr.u_con for m, tr in traces.items()},
            u_r=scenario.u_r,
            accepted={m: tr.accepted for m, tr in traces.items()},
            labels=DOF_LABELS,
            title=f"{name}: u_H against u_con (Fig. 5 style)",
        )
        save_png(fig, out / f"{name}_commands.png")
        if "we" in traces:
            we = traces["we"]
            fig = plot_effort_restitution(
                scenario.t,
                we.effort,
                we.e_c,
                labels=DOF_LABELS,
                title=f"{name}: WE-Filter W_c and e_c (Fig. 6 style)",
            )
            save_png(fig, out / f"{name}_we_effort.png")
    try:
        with (out / "metrics.csv").open("w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(["scenario", "mode", *_METRICS])
            for row in rows:
                writer.writerow(
                    [row.scenario, row.mode, *(f"{getattr(row, m):.6f}" for m in _METRICS)]
                )
    except OSError as err:
        raise EvaluationError(f"cannot write {str(out / 'metrics.csv')!r}: {err}") from err
    return rows


def _print_rows(rows: Sequence[DemoRow]) -> None:
    print(
        f"{'scenario':<22} {'mode':<12} {'action acc. (Eq. 8)':>19} "
        f"{'per-DOF acc. (Eq. 5)':>20} {'cosine dist (Eq. 7)':>20}"
    )
    for row in rows:
        print(
            f"{row.scenario:<22} {row.mode:<12} {row.action_acceptance_eq8:>19.3f} "
            f"{row.per_dof_acceptance_eq5:>20.3f} {row.cosine_distance_eq7:>20.4f}"
        )


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point of ``we_demo``."""
    args = _parser().parse_args(argv)
    try:
        rows = run_demo(
            args.out,
            modes=args.modes,
            scenarios=args.scenarios,
            rate_hz=args.rate,
            duration_s=args.duration,
            tolerance=args.tolerance,
        )
    except EvaluationError as err:
        print(f"we_demo: error: {err}", file=sys.stderr)
        return 1
    _print_rows(rows)
    print(f"plots and metrics.csv written to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
