"""The documents written from the committed results: ``docs/evaluation.md`` and the README's table.

A template is markdown with placeholders ``{{RUN:PATH}}`` or ``{{RUN:PATH|FORMAT}}``:

* ``RUN`` is a directory of ``results/`` (e.g. ``table1``) holding ``summary.json`` (``we_eval``)
  or ``sweep.json`` (``we_sweep``), and their ``table.md``;
* ``PATH`` is a dotted path into that JSON (``modes.we.success_rate.laplace``; a list index is a
  number), or one of: ``@table`` the run's ``table.md`` without its title line, ``@minutes`` its
  wall time in minutes (``config.wall_time_s``), ``@command`` its command line, ``@provenance``
  a line with the commit, dirty flag, seeds and the versions of numpy, SciPy and PyBullet;
* ``FORMAT`` a Python format spec (``.3f``, ``.0%``, ``d``); a JSON ``null`` is written ``n/a``.

A placeholder that names a missing run or path is an error (:class:`ResultsDocsError`), never
an empty cell. ``python -m we_evaluation.results_docs`` (``make docs``) writes the documents,
``--check`` only compares (exit 1 when a committed document differs from what it would write).
The README's part is the text between ``<!-- results:table1:begin -->`` and
``<!-- results:table1:end -->``; the rest of the README is left as it is.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections.abc import Sequence
from pathlib import Path

from we_evaluation.errors import EvaluationError

__all__ = [
    "README_BEGIN",
    "README_END",
    "ResultsDocsError",
    "main",
    "render",
    "replace_between_markers",
]

README_BEGIN = "<!-- results:table1:begin -->"
README_END = "<!-- results:table1:end -->"
_PLACEHOLDER = re.compile(r"\{\{\s*([A-Za-z0-9_.\-]+):([^|}]+?)\s*(?:\|\s*([^}]*?)\s*)?\}\}")


class ResultsDocsError(EvaluationError):
    """A template names a run or value that is not in ``results/``, or a document is stale."""


def _load(results: Path, run: str, cache: dict[str, dict]) -> dict:
    if run not in cache:
        for name in ("summary.json", "sweep.json"):
            path = results / run / name
            if path.is_file():
                cache[run] = json.loads(path.read_text(encoding="utf-8"))
                break
        else:
            raise ResultsDocsError(f"no summary.json or sweep.json in {str(results / run)!r}")
    return cache[run]


def _walk(data: object, path: str, where: str) -> object:
    for part in path.split("."):
        if isinstance(data, list) and part.isdigit() and int(part) < len(data):
            data = data[int(part)]
        elif isinstance(data, dict) and part in data:
            data = data[part]
        else:
            raise ResultsDocsError(f"{where}: no {part!r} on the path {path!r}")
    return data


def _provenance(data: dict) -> str:
    prov, cfg = data.get("provenance") or {}, data.get("config") or {}
    versions = ", ".join(f"{k} {v}" for k, v in (prov.get("versions") or {}).items())
    seeds = cfg.get("seeds") or [cfg.get("seed")]
    commit = (prov.get("commit") or "unknown")[:12]
    dirty = " (dirty checkout)" if prov.get("dirty") else ""
    return f"commit {commit}{dirty}, seeds {', '.join(map(str, seeds))}, {versions}"


def _value(results: Path, run: str, path: str, fmt: str | None, cache: dict) -> str:
    data = _load(results, run, cache)
    where = f"{{{{{run}:{path}}}}}"
    if path == "@table":
        table = (results / run / "table.md").read_text(encoding="utf-8").splitlines()
        body = table[1:] if table and table[0].startswith("# ") else table
        return "\n".join(body).strip("\n")
    if path == "@provenance":
        return _provenance(data)
    if path == "@command":
        return " ".join((data.get("provenance") or {}).get("command") or ["unknown"])
    if path == "@minutes":
        value: object = _walk(data, "config.wall_time_s", where) / 60.0  # type: ignore[operator]
        fmt = fmt or ".0f"
    else:
        value = _walk(data, path, where)
    if value is None:
        return "n/a"
    if isinstance(value, dict | list):
        raise ResultsDocsError(f"{where} is not a number or text but {type(value).__name__}")
    try:
        return format(value, fmt or "")
    except (TypeError, ValueError) as err:
        raise ResultsDocsError(f"{where}: format {fmt!r} does not apply to {value!r}") from err


def render(template: str, results: str | Path) -> str:
    """``template`` with every placeholder replaced by its value from ``results``."""
    results, cache = Path(results), {}
    return _PLACEHOLDER.sub(
        lambda m: _value(results, m.group(1), m.group(2).strip(), m.group(3), cache), template
    )


def replace_between_markers(text: str, insert: str) -> str:
    """``text`` with what lies between :data:`README_BEGIN` and :data:`README_END` replaced."""
    begin, end = text.find(README_BEGIN), text.find(README_END)
    if begin < 0 or end < begin:
        raise ResultsDocsError(f"the README has no {README_BEGIN} ... {README_END} section")
    head = text[: begin + len(README_BEGIN)]
    return f"{head}\n{insert.strip()}\n{text[end:]}"


def _outputs(args: argparse.Namespace) -> dict[Path, str]:
    evaluation = render(args.template.read_text(encoding="utf-8"), args.results)
    readme = replace_between_markers(
        args.readme.read_text(encoding="utf-8"),
        render(args.readme_template.read_text(encoding="utf-8"), args.results),
    )
    return {args.out: evaluation, args.readme: readme}


def main(argv: Sequence[str] | None = None) -> int:
    """Write (or with ``--check`` compare) the documents; exit 1 on a stale document."""
    parser = argparse.ArgumentParser(prog="python -m we_evaluation.results_docs")
    parser.add_argument("--results", type=Path, default=Path("results"))
    parser.add_argument("--template", type=Path, default=Path("docs/templates/evaluation.md.in"))
    parser.add_argument("--out", type=Path, default=Path("docs/evaluation.md"))
    parser.add_argument(
        "--readme-template", type=Path, default=Path("docs/templates/readme_table1.md.in")
    )
    parser.add_argument("--readme", type=Path, default=Path("README.md"))
    parser.add_argument("--check", action="store_true", help="compare only; exit 1 if stale")
    args = parser.parse_args(argv)
    try:
        outputs = _outputs(args)
    except (OSError, ResultsDocsError) as err:
        print(f"results_docs: {err}", file=sys.stderr)
        return 2
    stale = [p for p, text in outputs.items() if not p.is_file() or p.read_text("utf-8") != text]
    if args.check:
        for path in stale:
            print(f"results_docs: {path} differs from what `make docs` writes", file=sys.stderr)
        return 1 if stale else 0
    for path, text in outputs.items():
        if path in stale:
            path.write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
