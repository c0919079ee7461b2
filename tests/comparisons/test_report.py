"""Reports: strict JSON, Markdown, JUnit and a self-contained HTML page, all showing a
disagreeing engine's failure with its numbers."""

from __future__ import annotations

import base64
import copy
import json
import math
import re
import xml.etree.ElementTree as ET
from collections import Counter
from pathlib import Path

import pytest
from synthetic_results import F_MAX, build_results

from comparisons.declarations import find_sweeps
from comparisons.report import complete_summary, junit_xml, strict, write_reports
from comparisons.report_html import html_report


def _no_constants(name):
    raise AssertionError(f"non-strict JSON token {name}")


def _yade_force_fail(checks):
    rows = [c for c in checks if (c["case"], c["engine"], c["observable"],
                                  c["reference_kind"]) ==
            ("elastic_impact", "yade", "max_normal_force_N", "engine:own")]
    assert len(rows) == 1
    return rows[0]


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """One disagreeing results directory with every format written (shared: read-only)."""
    out = tmp_path_factory.mktemp("written") / "results"
    summary = build_results(out, disagree=True)
    main = write_reports(out, summary, ["html", "md", "json", "junit"])
    return out, summary, main


def test_write_reports_writes_every_format_and_returns_the_html(written):
    out, _, main = written
    assert main == out / "report.html"
    for name in ("report.html", "report.md", "summary.json", "junit.xml"):
        assert (out / name).stat().st_size > 0


def test_the_main_report_is_the_first_format_asked_for_without_html(results):
    out, summary = results
    assert write_reports(out, summary, ["md"]) == out / "report.md"
    assert not (out / "report.html").exists()
    with pytest.raises(ValueError, match="pdf"):
        write_reports(out, summary, ["pdf"])


def test_write_reports_leaves_the_callers_summary_untouched(results):
    out, summary = results
    before = copy.deepcopy(summary)
    write_reports(out, summary, ["json"])
    assert summary == before


def test_summary_json_is_strict_and_keeps_the_schema(written):
    out, summary, _ = written
    text = (out / "summary.json").read_text()
    data = json.loads(text, parse_constant=_no_constants)
    assert data["schema_version"] == 1 and set(data) >= {"runs", "checks"}
    run = data["runs"][0]
    assert set(run) >= {"case", "variant", "params", "engine", "engine_version", "status",
                        "reason", "wall_s", "run_dir", "native_parameters", "observables"}
    assert run["params"]["wall_youngs_modulus_Pa"] == "inf"
    for c in data["checks"]:
        assert set(c) == {"case", "variant", "engine", "observable", "value", "reference",
                           "reference_kind", "abs_error", "rel_error", "tolerance",
                           "tolerance_kind", "verdict", "reason"}
    fail = _yade_force_fail(data["checks"])
    assert fail["verdict"] == "fail" and fail["rel_error"] == pytest.approx(0.05)
    assert len(data["checks"]) > len(summary["checks"])  # cross-engine + curve rows added


def test_strict_turns_non_finite_into_null_and_infinite_parameters_into_inf():
    data = strict({"params": {"E": math.inf, "nested": [-math.inf]},
                   "native_parameters": {"E_w": math.inf},
                   "observables": {"x": math.nan, "y": math.inf},
                   "checks": [{"rel_error": math.inf, "value": 1.5}]})
    assert data == {"params": {"E": "inf", "nested": ["-inf"]},
                    "native_parameters": {"E_w": "inf"},
                    "observables": {"x": None, "y": None},
                    "checks": [{"rel_error": None, "value": 1.5}]}
    json.dumps(data, allow_nan=False)


def test_markdown_shows_the_matrix_and_the_failing_numbers(written):
    out, _, _ = written
    md = (out / "report.md").read_text()
    assert "## Summary matrix" in md and "| case | own | liggghts | yade | lammps |" in md
    line = next(ln for ln in md.splitlines()
                if ln.startswith("| default | yade | max_normal_force_N | engine:own |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    value, ref, rel, tol, verdict = cells[4], cells[5], cells[6], cells[7], cells[8]
    assert float(value) == pytest.approx(1.05 * F_MAX, rel=1e-3)
    assert float(ref) == pytest.approx(F_MAX, rel=1e-3)
    assert rel == "5.000 %" and tol == "0.500 %" and verdict == "fail"
    assert "### Native parameters" in md and "youngsModulus_wall" in md
    assert "## bonded_beam_break" in md and "YADE bonds do not break by bending moment" in md


def test_junit_has_one_testcase_per_check_and_valid_structure(written):
    out, _, _ = written
    full = json.loads((out / "summary.json").read_text())
    checks = full["checks"]
    root = ET.parse(out / "junit.xml").getroot()
    assert root.tag == "testsuites"
    cases = root.findall("./testsuite/testcase")
    assert len(cases) == len(checks) == int(root.get("tests"))
    for tc in cases:
        assert tc.get("classname") and tc.get("name") and tc.get("time") is not None
        assert len([e for e in tc if e.tag in ("failure", "error", "skipped")]) <= 1
    # no dot in a classname (a CI viewer splits it into packages): the variant is in the name
    expect = Counter((f"{c['case']}/{c['engine']}",
                      f"{c['variant']}: {c['observable']} vs {c['reference_kind']}")
                     for c in checks)
    got = Counter((tc.get("classname"), tc.get("name")) for tc in cases)
    assert got == expect and max(got.values()) == 1  # every check exactly once
    verdicts = Counter(c["verdict"] for c in checks)
    assert int(root.get("failures")) == verdicts["fail"] == len(root.findall(".//failure"))
    assert int(root.get("errors")) == verdicts["error"] == len(root.findall(".//error"))
    assert int(root.get("skipped")) == verdicts["unsupported"] + verdicts["not-comparable"] \
        == len(root.findall(".//skipped"))
    for suite in root.findall("testsuite"):
        assert int(suite.get("tests")) == len(suite.findall("testcase"))
        assert int(suite.get("failures")) == len(suite.findall("testcase/failure"))
        assert int(suite.get("skipped")) == len(suite.findall("testcase/skipped"))
    tc = next(t for t in cases if t.get("classname") == "elastic_impact/yade"
              and t.get("name") == "default: max_normal_force_N vs engine:own")
    msg = tc.find("failure").get("message")
    assert "rel error 5.000 %" in msg and f"{1.05 * F_MAX:.4g}"[:5] in msg
    skipped = next(t for t in cases if t.get("classname") == "elastic_impact/lammps")
    assert "no wall material of that kind" in skipped.find("skipped").get("message")


def test_an_error_verdict_becomes_a_junit_error():
    summary = {"runs": [], "checks": [{
        "case": "c", "variant": "default", "engine": "own", "observable": "x", "value": None,
        "reference": 1.0, "reference_kind": "theory", "abs_error": None, "rel_error": None,
        "tolerance": 0.01, "tolerance_kind": "rel", "verdict": "error",
        "reason": "run timeout: no result after 900 s"}]}
    root = ET.fromstring(junit_xml(summary))
    err = root.find(".//testcase/error")
    assert err is not None and "timeout" in err.get("message")
    assert root.get("errors") == "1" and root.get("failures") == "0"


def test_html_is_self_contained_and_shows_the_failure(written):
    out, _, main = written
    html = main.read_text()
    assert "<script" not in html.lower()
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", html)
    assert "<link" not in html.lower() and "@import" not in html
    imgs = re.findall(r'<img[^>]*src="([^"]*)"', html)
    assert len(imgs) >= 8
    for src in imgs:
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    for sid in ("summary", "summary-matrix", "problems", "case-elastic_impact",
                "native-elastic_impact", "plots-elastic_impact", "scene-elastic_impact",
                "checks-elastic_impact", "case-restitution_drop", "case-bonded_beam_break"):
        assert f'id="{sid}"' in html, sid
    # The failing check row, in the failures table at the top ...
    row = re.search(r'<tr class="v-fail"[^>]*>\s*<td>elastic_impact</td><td>default</td>'
                    r'<td>yade</td>\s*<td>max_normal_force_N</td><td>engine:own</td>(.*?)</tr>',
                    html, re.S)
    assert row and "5.000 %" in row.group(1)
    # ... and in its case, the engines' values side by side with the 5 % spread, failing.
    section = html[html.index('id="checks-elastic_impact-engine"'):]
    row = re.search(r'<tr class="v-fail"><td>default</td><td>max_normal_force_N</td>(.*?)</tr>',
                    section, re.S)
    assert row and "5 %" in row.group(1) and "yade" in row.group(1)
    own, liggghts, yade, lammps = re.findall(r'<td class="num">([^<]*)</td>', row.group(1))[:4]
    assert float(own) == pytest.approx(F_MAX, rel=1e-3) and liggghts == own
    assert float(yade) == pytest.approx(1.05 * float(own), rel=1e-5) and lammps == "—"
    for link in re.findall(r'<a href="(runs/[^"]+)"', html):
        assert (out / link).is_dir()
    assert "Force–overlap" in html and "Load–deflection" in html and "Energy balance" in html


def test_html_sweep_plots_and_3d_fallback(results):
    out, summary = results
    full = complete_summary(out, summary)
    html = html_report(full, out, use_pyvista=False)
    assert "drawn with matplotlib 3D (pyvista disabled)" in html
    assert 'id="fig-restitution_drop-sweep0-restitution_measured"' in html


def test_find_sweeps_groups_variants_that_differ_in_one_parameter(results):
    _, summary = results
    runs = [r for r in summary["runs"] if r["case"] == "restitution_drop"]
    sweeps = find_sweeps(runs)
    assert [s["param"] for s in sweeps] == ["restitution"]
    assert sweeps[0]["variants"] == ["restitution=0.2", "restitution=0.5", "restitution=0.8"]
    two = [{"variant": "a", "params": {"p": 1, "q": 1}}, {"variant": "b",
                                                           "params": {"p": 2, "q": 2}}]
    assert find_sweeps(two) == []  # differ in two parameters: not a sweep


def test_the_report_command_writes_every_format(results, cli):
    out, _ = results
    proc = cli("report", str(out), "--format", "md", "--format", "junit")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().endswith(str(Path(out) / "report.md"))
    assert (out / "junit.xml").exists() and (out / "report.md").exists()
