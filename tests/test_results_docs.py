"""docs/evaluation.md and the README's results table are what `make docs` writes from results/.

No result number in either is typed by hand: both come from docs/templates/ and the committed
runs in results/ (we_evaluation.results_docs). This test fails when a committed document differs
from what the generator writes, e.g. after a rerun of `make results` without `make docs`, or an
edit of docs/evaluation.md instead of its template.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from we_evaluation.results_docs import README_BEGIN, README_END, render, replace_between_markers

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"
TEMPLATES = ROOT / "docs" / "templates"


def test_docs_evaluation_md_is_generated_from_results():
    expected = render((TEMPLATES / "evaluation.md.in").read_text(encoding="utf-8"), RESULTS)
    actual = (ROOT / "docs" / "evaluation.md").read_text(encoding="utf-8")
    assert actual == expected, "docs/evaluation.md is stale: run `make docs`"


def test_the_readme_table_is_generated_from_results():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert README_BEGIN in readme
    assert README_END in readme
    table = render((TEMPLATES / "readme_table1.md.in").read_text(encoding="utf-8"), RESULTS)
    assert readme == replace_between_markers(readme, table), "README table stale: `make docs`"


@pytest.mark.parametrize("run", sorted(p.name for p in RESULTS.iterdir() if p.is_dir()))
def test_every_committed_run_carries_its_provenance(run):
    path = RESULTS / run / "summary.json"
    if not path.exists():
        path = RESULTS / run / "sweep.json"
    prov = json.loads(path.read_text(encoding="utf-8"))["provenance"]
    assert len(prov["commit"]) == 40
    assert isinstance(prov["dirty"], bool)
    assert prov["command"]
    assert set(prov["versions"]) == {"numpy", "scipy", "pybullet"}
