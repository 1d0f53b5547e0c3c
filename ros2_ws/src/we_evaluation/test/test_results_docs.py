"""The documents written from results/: placeholders, missing values refused, README markers."""

import json

import pytest
from we_evaluation.results_docs import (
    README_BEGIN,
    README_END,
    ResultsDocsError,
    main,
    render,
    replace_between_markers,
)

SUMMARY = {
    "config": {"seeds": [0, 1], "wall_time_s": 750.0},
    "provenance": {"commit": "0123456789abcdef", "dirty": False,
                   "command": ["we_eval", "--episodes", "90"],
                   "versions": {"numpy": "1.26.4", "scipy": "1.13.1"}},
    "modes": {"we": {"success_rate": {"laplace": 0.953}, "completion_time_s": {"low": None}}},
    "rows": [{"x": 2.5}],
}  # fmt: skip


@pytest.fixture
def results(tmp_path):
    run = tmp_path / "table1"
    run.mkdir()
    (run / "summary.json").write_text(json.dumps(SUMMARY))
    (run / "table.md").write_text("# Title\n\n| a | b |\n|---|---|\n")
    return tmp_path


def test_placeholders_take_values_formats_and_nulls(results):
    text = render(
        "s {{table1:modes.we.success_rate.laplace|.2f}}, "
        "{{ table1:modes.we.success_rate.laplace |.0%}} "
        "low {{table1:modes.we.completion_time_s.low}} row {{table1:rows.0.x}}",
        results,
    )
    assert text == "s 0.95, 95% low n/a row 2.5"


def test_special_placeholders_give_table_minutes_command_and_provenance(results):
    assert render("{{table1:@table}}", results) == "| a | b |\n|---|---|"
    assert render("{{table1:@minutes}} min", results) == "12 min"
    assert render("`{{table1:@command}}`", results) == "`we_eval --episodes 90`"
    assert render("{{table1:@provenance}}", results) == (
        "commit 0123456789ab, seeds 0, 1, numpy 1.26.4, scipy 1.13.1"
    )


@pytest.mark.parametrize(
    ("template", "match"),
    [
        ("{{table2:modes}}", "no summary.json or sweep.json"),
        ("{{table1:modes.mda.success_rate}}", "no 'mda' on the path"),
        ("{{table1:modes.we}}", "is not a number or text but dict"),
        ("{{table1:rows.0.x|d}}", "format 'd' does not apply to 2.5"),
    ],
)
def test_a_missing_or_unprintable_value_is_an_error(results, template, match):
    with pytest.raises(ResultsDocsError, match=match):
        render(template, results)


def test_only_the_text_between_the_readme_markers_is_replaced():
    readme = f"top\n{README_BEGIN}\nold table\n{README_END}\nbottom\n"
    assert (
        replace_between_markers(readme, "new\n")
        == f"top\n{README_BEGIN}\nnew\n{README_END}\nbottom\n"
    )
    with pytest.raises(ResultsDocsError, match="no <!-- results:table1:begin -->"):
        replace_between_markers("no markers", "x")


def test_check_reports_a_stale_document_and_writing_makes_it_current(results, tmp_path):
    (tmp_path / "t.md.in").write_text("rate {{table1:modes.we.success_rate.laplace|.3f}}\n")
    (tmp_path / "r.md.in").write_text("{{table1:@table}}")
    (tmp_path / "README.md").write_text(f"x\n{README_BEGIN}\n{README_END}\n")
    args = ["--results", str(results), "--template", str(tmp_path / "t.md.in"),
            "--out", str(tmp_path / "eval.md"), "--readme-template", str(tmp_path / "r.md.in"),
            "--readme", str(tmp_path / "README.md")]  # fmt: skip
    assert main([*args, "--check"]) == 1
    assert main(args) == 0
    assert (tmp_path / "eval.md").read_text() == "rate 0.953\n"
    assert "| a | b |" in (tmp_path / "README.md").read_text()
    assert main([*args, "--check"]) == 0
