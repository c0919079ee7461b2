"""The reports' first screen: the accuracy table (each engine's error against theory, the worst
variant named, pitfall demonstrations left out, graded against the tolerance), the matrices
(an engine's own checks; each engine pair once), the check tables' order, the sweep plots'
titles and styles, and the page's order in HTML and Markdown."""

from __future__ import annotations

import base64
import io
import re
from pathlib import Path

import pytest
from PIL import Image
from synthetic_results import run_record, theory_row

from comparisons import plots
from comparisons.accuracy import GOOD_FRACTION, accuracy_rows, agreement_rows, grade
from comparisons.declarations import find_sweeps, sweep_labels
from comparisons.pairwise import cross_engine_checks
from comparisons.report import complete_summary, write_reports
from comparisons.report_html import html_report
from comparisons.summary_view import (
    cell_verdict,
    engines_of,
    matrix,
    pair_groups,
    pair_matrix,
    table_order,
)

TOL = 0.005
#: (variant, params, {engine: relative error of restitution_measured}); None: unsupported.
DROP = (
    ("default", {"restitution": 0.5}, {"own": 1e-4, "liggghts": 8e-4, "yade": 2e-4}),
    ("restitution=0.1", {"restitution": 0.1}, {"own": 3e-3, "liggghts": 6e-4, "yade": None}),
    ("restitution=0.9", {"restitution": 0.9}, {"own": -2e-4, "liggghts": 9e-4, "yade": 1e-2}),
    # A pitfall demonstration: wrong on purpose, by far the largest errors.
    ("translation=naive", {"restitution": 0.5, "translation": "naive"},
     {"own": 0.3, "liggghts": -0.4, "yade": 0.2}),
)


def drop_summary() -> dict:
    """restitution_drop on three engines with known errors (summary rows only), completed with
    the cross-engine checks."""
    runs, checks = [], []
    for variant, params, errors in DROP:
        e = params["restitution"]
        for eng, err in errors.items():
            params = {"translation": "faithful", **params}
            if err is None:
                runs.append(run_record("restitution_drop", variant, eng, params, None, {},
                                       status="unsupported", reason="no tension in this law"))
                checks.append({"case": "restitution_drop", "variant": variant, "engine": eng,
                               "observable": "restitution_measured", "value": None,
                               "reference": e, "reference_kind": "theory", "abs_error": None,
                               "rel_error": None, "tolerance": TOL, "tolerance_kind": "rel",
                               "verdict": "unsupported", "reason": "no tension in this law"})
                continue
            value = e * (1 + err)
            runs.append(run_record("restitution_drop", variant, eng, params, None,
                                   {"restitution_measured": value}))
            checks.append(theory_row("restitution_drop", variant, eng, "restitution_measured",
                                     value, e, TOL, "rel"))
    summary = {"schema_version": 1, "runs": runs, "checks": checks}
    summary["checks"] = checks + cross_engine_checks(summary)
    return summary


def _row(summary, case="restitution_drop", observable="restitution_measured"):
    return next(r for r in accuracy_rows(summary) if (r.case, r.observable) == (case, observable))


def test_the_accuracy_row_names_the_worst_variant_and_the_default_error():
    row = _row(drop_summary())
    own, liggghts, yade = row.engines
    assert (own.engine, liggghts.engine, yade.engine) == ("own", "liggghts", "yade")
    assert own.default.value == pytest.approx(1e-4) and own.default.variant == "default"
    assert own.worst.value == pytest.approx(3e-3) and own.worst.variant == "restitution=0.1"
    assert liggghts.worst.value == pytest.approx(9e-4)
    assert liggghts.worst.variant == "restitution=0.9"
    assert yade.worst.value == pytest.approx(1e-2) and yade.worst.variant == "restitution=0.9"
    # yade could not run one variant: its worst is over the two it ran.
    assert (own.variants, liggghts.variants, yade.variants, row.variants) == (3, 3, 2, 3)


def test_pitfall_demonstrations_count_neither_in_the_accuracy_table_nor_in_the_matrix():
    summary = drop_summary()
    row = _row(summary)
    assert all(a.worst.variant != "translation=naive" for a in row.engines)
    assert all(a.worst.value < 0.1 for a in row.engines)
    assert row.spread.variant != "translation=naive" and row.spread.value < 0.1
    cell = matrix(summary)[("restitution_drop", "own")]
    assert cell.counts["pass"] == 3 and cell.variants == 3  # the naive variant's check is out
    pairs = pair_matrix(summary)[("restitution_drop", ("own", "liggghts"))]
    assert pairs.variants == 3


def test_the_errors_are_graded_against_the_tolerance():
    row = _row(drop_summary())
    own, liggghts, yade = row.engines
    assert own.default.grade == "good"  # 1e-4 < 10 % of 5e-3
    assert own.worst.grade == "within"  # 3e-3 <= 5e-3
    assert liggghts.default.grade == "within"  # 8e-4 > 5e-4
    assert yade.worst.grade == "beyond"  # 1e-2 > 5e-3
    check = {"tolerance": 0.01, "tolerance_kind": "rel"}
    assert grade({**check, "rel_error": GOOD_FRACTION * 0.01}) == "good"
    assert grade({**check, "rel_error": 1.01 * GOOD_FRACTION * 0.01}) == "within"
    assert grade({**check, "rel_error": -0.01}) == "within"
    assert grade({**check, "rel_error": 0.0101}) == "beyond"
    assert grade({"tolerance": None, "tolerance_kind": "rel", "rel_error": 0.0}) == "none"
    # An absolute tolerance judges the absolute error, whatever the relative one is.
    assert grade({"tolerance": 0.5, "tolerance_kind": "abs", "abs_error": 0.1,
                  "rel_error": 10.0}) == "within"


def test_the_spread_is_the_largest_difference_of_any_two_engines():
    row = _row(drop_summary())
    expected = []
    for variant, params, errors in DROP[:3]:
        values = {eng: params["restitution"] * (1 + err) for eng, err in errors.items()
                  if err is not None}
        expected += [(abs(a - b) / abs(b), variant) for ea, a in values.items()
                     for eb, b in values.items() if ea != eb]
    value, variant = max(expected)
    assert row.spread.value == pytest.approx(value) and row.spread.variant == variant
    assert set(row.spread.pair) == {"own", "yade"} and variant == "restitution=0.9"
    defaults = {eng: 0.5 * (1 + err) for eng, err in DROP[0][2].items()}
    assert row.spread_default.value == pytest.approx(
        max(abs(a - b) / abs(b) for a in defaults.values() for b in defaults.values()))


def test_not_comparable_and_unsupported_checks_give_no_error(results):
    _, summary = results
    full = complete_summary(None, summary)
    beam = next(r for r in accuracy_rows(full)
                if (r.case, r.observable) == ("bonded_beam_break", "broken_bond_index"))
    yade = next(a for a in beam.engines if a.engine == "yade")
    assert yade.worst is None and yade.note == "not comparable"
    impact = next(r for r in accuracy_rows(full) if r.case == "elastic_impact")
    lammps = next(a for a in impact.engines if a.engine == "lammps")
    assert lammps.worst is None and lammps.note == "unsupported"


def test_the_matrix_counts_an_engines_own_theory_checks_and_each_pair_once(results):
    _, summary = results
    full = complete_summary(None, summary)
    engines = engines_of(full)
    cells = matrix(full)
    impact = [c for c in full["checks"] if c["case"] == "elastic_impact"]
    own_theory = [c for c in impact if c["engine"] == "own" and c["reference_kind"] == "theory"]
    assert sum(cells[("elastic_impact", "own")].counts.values()) == len(own_theory) == 4
    lammps = cells[("elastic_impact", "lammps")]
    assert lammps.counts["unsupported"] == 4 and lammps.unsupported_variants == 1
    # yade's not-comparable bond index does not turn its passing beam amber.
    beam = cells[("bonded_beam_break", "yade")]
    assert beam.counts["not-comparable"] == 1 and beam.verdict == "pass"
    pairs = pair_matrix(full)
    between = [c for c in impact if c["reference_kind"].startswith("engine:")]
    counted = sum(sum(cell.counts.values()) for (case, _), cell in pairs.items()
                  if case == "elastic_impact")
    assert len(between) == 2 * counted  # stored once per direction, counted once per pair
    assert ("elastic_impact", ("liggghts", "own")) not in pairs  # pairs in engine order
    assert pairs[("elastic_impact", ("own", "lammps"))].verdict == "unsupported"
    assert pairs[("elastic_impact", ("own", "yade"))].verdict == "pass"  # synthetic: identical
    assert len(pair_groups(between, engines)) == counted


def test_a_disagreeing_pair_fails_once(disagreeing_results):
    out, summary = disagreeing_results
    full = complete_summary(out, summary)
    cell = pair_matrix(full)[("elastic_impact", ("own", "yade"))]
    both = [c for c in full["checks"] if c["case"] == "elastic_impact"
            and c["observable"] == "max_normal_force_N"
            and (c["engine"], c["reference_kind"]) in (("own", "engine:yade"),
                                                       ("yade", "engine:own"))]
    assert len(both) == 2 and all(c["verdict"] == "fail" for c in both)
    # Both directions fail, for the peak force and for the force curve: each is one comparison.
    failing = [c for c in full["checks"] if c["case"] == "elastic_impact"
               and c["verdict"] == "fail" and (c["engine"], c["reference_kind"])
               in (("own", "engine:yade"), ("yade", "engine:own"))]
    observables = {c["observable"] for c in failing}
    assert observables == {"max_normal_force_N", "curve:fz_N(t)"}
    assert len(failing) == 2 * len(observables)
    assert cell.verdict == "fail" and cell.counts["fail"] == len(observables)
    agreed = next(a for a in agreement_rows(full["checks"], engines_of(full))
                  if (a.case, a.variant, a.observable)
                  == ("elastic_impact", "default", "max_normal_force_N"))
    assert agreed.verdict == "fail" and "yade" in agreed.spread.pair
    assert agreed.spread.value == pytest.approx(0.05, rel=1e-6)
    assert dict(agreed.values)["yade"] == pytest.approx(1.05 * dict(agreed.values)["own"])


def test_cell_verdict_colours_failures_then_passes_then_the_rest():
    assert cell_verdict({"pass": 5, "not-comparable": 3, "unsupported": 2}) == "pass"
    assert cell_verdict({"pass": 5, "fail": 1}) == "fail"
    assert cell_verdict({"pass": 5, "error": 1, "fail": 1}) == "error"
    assert cell_verdict({"not-comparable": 3, "unsupported": 2}) == "not-comparable"
    assert cell_verdict({"unsupported": 2}) == "unsupported"
    assert cell_verdict({}) is None


def test_check_tables_list_failures_then_passes_and_collapse_what_was_not_judged(written):
    verdicts = ["unsupported", "pass", "not-comparable", "fail", "pass", "error"]
    ordered = [c["verdict"] for c in table_order({"verdict": v, "i": k}
                                                 for k, v in enumerate(verdicts))]
    assert ordered == ["error", "fail", "pass", "pass", "not-comparable", "unsupported"]
    out, _ = written
    html = (out / "report.html").read_text()
    theory = html[html.index('id="checks-elastic_impact-theory"'):
                  html.index('id="checks-elastic_impact-engine"')]
    judged, _, rest = theory.partition('<details class="rest">')
    shown = re.findall(r'<tr class="v-([a-z-]+)">', judged)
    assert shown == sorted(shown, key=["error", "fail", "pass"].index) and "fail" in shown
    assert "unsupported" not in shown
    assert "4 rows not judged" in rest and re.findall(r'<tr class="v-([a-z-]+)">', rest) == [
        "unsupported"] * 4
    md = (out / "report.md").read_text()
    impact = md[md.index("### Checks", md.index("## elastic_impact")):
                md.index("## restitution_drop")]
    listed, _, collapsed = impact.partition("<details><summary>")
    assert "| unsupported |" not in listed and "| unsupported |" in collapsed


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    from synthetic_results import build_results

    out = tmp_path_factory.mktemp("accuracy") / "results"
    write_reports(out, build_results(out, disagree=True), ["html", "md"])
    return out, None


def test_the_accuracy_table_comes_first_in_html_and_markdown(written):
    out, _ = written
    html = (out / "report.html").read_text()
    assert html.index('<section id="accuracy">') < html.index('id="summary-matrix"') \
        < html.index('id="pair-matrix"') < html.index('id="case-elastic_impact"')
    table = html[html.index('id="accuracy-table"'):html.index('<section id="summary">')]
    row = re.search(r'<tr id="accuracy-elastic_impact-max_normal_force_N">(.*?)</tr>', table,
                    re.S).group(1)
    cells = re.findall(r"<td>(.*?)</td>", row, re.S)
    assert "acc-good" in cells[1] and "acc-beyond" in cells[3] and "5 %" in cells[3]
    assert "unsupported" in cells[4] and "acc-beyond" in cells[5] and "own–yade" in cells[5]
    md = (out / "report.md").read_text()
    assert md.index('<a id="accuracy"></a>') < md.index("## Accuracy") \
        < md.index("## Summary matrix") < md.index("## elastic_impact")
    line = next(ln for ln in md.splitlines()
                if ln.startswith("| elastic_impact | max_normal_force_N |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[2] == "0.500 %" and cells[5].startswith("default 5 % ✗")
    assert cells[6] == "unsupported" and "(own–yade)" in cells[7]


# --- sweeps -----------------------------------------------------------------------------------
#: The restitution teaching sweep: three arms at zero gravity and one with gravity.
ARMS = ({"damping_law": "standard", "tension_at_separation": True, "gravity_m_s2": 0.0},
        {"damping_law": "standard", "tension_at_separation": False, "gravity_m_s2": 0.0},
        {"damping_law": "clamp_corrected", "tension_at_separation": False, "gravity_m_s2": 0.0},
        {"damping_law": "clamp_corrected", "tension_at_separation": False, "gravity_m_s2": 9.81})


def arm_runs() -> list[dict]:
    runs = []
    for arm in ARMS:
        for e in (0.1, 0.5, 0.9):
            params = {"gravity_m_s2": arm["gravity_m_s2"],
                      "tension_at_separation": arm["tension_at_separation"],
                      "damping_law": arm["damping_law"], "restitution": e}
            variant = ",".join(f"{k}={v}" for k, v in sorted(params.items()))
            for eng in ("own", "liggghts"):
                runs.append(run_record("restitution_drop", variant, eng, params, None,
                                       {"restitution_measured": e}))
    return runs


def test_every_sweep_title_names_what_sets_it_apart():
    runs = arm_runs()
    sweeps = find_sweeps(runs)
    arms = [s for s in sweeps if s["param"] == "restitution"]
    assert len(arms) == 4
    labels = sweep_labels(sweeps, ["gravity_m_s2", "tension_at_separation", "damping_law"])
    by_param: dict[str, list] = {}
    for s, label in zip(sweeps, labels, strict=True):
        by_param.setdefault(s["param"], []).append(tuple(label.items()))
        assert all(s["fixed"][k] == v for k, v in label.items())
    for param, titles in by_param.items():
        assert len(set(titles)) == len(titles), param
    # The four arms need all three parameters: two share any two of them.
    assert {tuple(k for k, _ in t) for t in by_param["restitution"]} == {
        ("gravity_m_s2", "tension_at_separation", "damping_law")}
    summary = {"schema_version": 1, "runs": runs, "checks": []}
    html = html_report(summary, Path("."), use_pyvista=False)
    titles = re.findall(r'<figure id="fig-[^"]*sweep[^"]*">\s*<img alt="([^"]*)"', html)
    assert len(titles) == len(set(titles)) >= 4
    assert ("restitution_measured vs restitution — gravity_m_s2=0, "
            "tension_at_separation=true, damping_law=standard") in titles


def test_two_value_and_categorical_sweeps_are_points_not_lines():
    def engine_lines(points):
        fig, _, _ = plots.sweep_plot("c", "p", "y", points, [], None)
        ax = fig.axes[0]
        return [ln for ln in ax.get_lines() if ln.get_label() in ("own", "yade")]

    three = [(x, eng, x + k) for x in (0.1, 0.5, 0.9) for k, eng in enumerate(("own", "yade"))]
    assert all(ln.get_linestyle() != "None" for ln in engine_lines(three))
    two = [p for p in three if p[0] != 0.5]
    lines = engine_lines(two)
    assert len(lines) == 2 and all(ln.get_linestyle() == "None" for ln in lines)
    # Side by side at each value, never on top of each other.
    assert lines[0].get_xdata()[0] != lines[1].get_xdata()[0]
    cats = [(v, eng, 1.0) for v in (True, False) for eng in ("own", "yade")]
    lines = engine_lines(cats)
    assert all(ln.get_linestyle() == "None" for ln in lines)
    fig, _, _ = plots.sweep_plot("c", "p", "y", cats, [], None)
    assert [t.get_text() for t in fig.axes[0].get_xticklabels()] == ["false", "true"]


def test_figures_are_palette_pngs_no_larger_than_matplotlibs():
    fig, _, _ = plots.sweep_plot("c", "p", "y", [(x, "own", x * x) for x in (1, 2, 3)], [],
                                 None)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=plots.DPI, bbox_inches="tight")
    uri = plots.png_uri(buf.getvalue())
    png = base64.b64decode(uri.split(",", 1)[1])
    with Image.open(io.BytesIO(png)) as im:
        assert im.mode == "P" and len(im.getcolors()) <= plots.PNG_COLOURS
        assert im.size[0] <= 6.0 * plots.DPI + 10  # the width the page shows
    assert len(png) <= len(buf.getvalue())


def test_markdown_has_the_matrix_of_pairs(written):
    out, _ = written
    md = (out / "report.md").read_text()
    header = next(ln for ln in md.splitlines() if ln.startswith("| case | own–liggghts"))
    assert header.count("–") == 6  # each pair of the four engines once
    row = next(ln for ln in md.splitlines()[md.splitlines().index(header):]
               if ln.startswith("| elastic_impact |"))
    own_yade = [c.strip() for c in row.strip("|").split("|")][2]
    assert own_yade.startswith("**fail**: 2 fail, ")  # the peak force and the force curve
