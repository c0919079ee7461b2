"""Scores against published curves: Kratos's normalised L1 error, its two pairings, and the
check rows a figure's scores give (comparisons.published)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from comparisons.checks import CHECK_FIELDS
from comparisons.declarations import (
    CaseDeclaration,
    FigureDeclaration,
    FigureScore,
    Notes,
)
from comparisons.published import figure_checks, normalised_l1_error, paired_points
from comparisons.report import complete_summary

REF_X = (0.0, 1.0, 2.0, 3.0, 4.0)
REF_Y = (1.0, 2.0, 3.0, 4.0, 5.0)


def test_points_off_by_a_tenth_everywhere_have_the_error_of_its_share_of_the_sum():
    x = np.array(REF_X)
    error = normalised_l1_error(REF_X, REF_Y, x, np.array(REF_Y) + 0.1)
    assert error == pytest.approx(0.5 / 15.0, rel=1e-12)


def test_interpolation_pairs_points_inside_the_curve_and_only_those():
    got, ref = paired_points(REF_X, REF_Y, [0.5, 3.25, 4.5, -1.0], [0.0, 0.0, 9.0, 9.0])
    assert ref.tolist() == [1.5, 4.25]  # the curve is linear: interpolation is exact
    assert got.tolist() == [0.0, 0.0]


def test_a_point_on_the_curves_end_up_to_rounding_is_inside_it():
    got, ref = paired_points(REF_X, REF_Y, [4.000000000000001, 4.001], [5.0, 5.0])
    assert got.tolist() == [5.0] and ref.tolist() == [5.0]


def test_matching_pairs_each_reference_point_with_the_nearest_point_within_reach():
    # Kratos's pairing: 1.1 and 1.3 are both within 0.5 of 1.0, the nearer one is taken; 2.7
    # is 0.3 from 3.0; nothing is near 0, 2 or 4
    got, ref = paired_points(REF_X, REF_Y, [1.1, 1.3, 2.7], [7.0, 8.0, 9.0], match=0.35)
    assert ref.tolist() == [2.0, 4.0] and got.tolist() == [7.0, 9.0]


def test_nothing_paired_is_not_a_number():
    assert math.isnan(normalised_l1_error(REF_X, REF_Y, [10.0], [1.0]))


def _summary(scores, points):
    figure = FigureDeclaration("fig", "a figure", "x", "y", tuple(points), (), "", tuple(scores))
    case = CaseDeclaration("elastic_impact", "", Notes("p"), (), (), (figure,), ())
    return {"schema_version": 1, "runs": [], "checks": [], "cases": [case.to_dict()]}


def _score(**kw):
    base = dict(key="figure=fig-part", observable="published:y", kind="published:paper-2011",
                label="the paper's curve", x=REF_X, y=REF_Y, tolerance=0.05)
    return FigureScore(**{**base, **kw})


def test_each_engine_gets_a_row_judged_on_the_normalised_l1_error_of_its_part():
    exact = [(x, "own", y) for x, y in zip(REF_X, REF_Y, strict=True)]
    off = [(x, "lammps", 1.1 * y) for x, y in zip(REF_X, REF_Y, strict=True)]
    # the part x >= 2 only: a point at x = 0 far off the curve does not count
    stray = [(0.0, "lammps", 100.0)]
    rows = figure_checks(_summary([_score(x_min=2.0)], exact + off + stray))
    by = {r["engine"]: r for r in rows}
    assert set(by) == {"own", "lammps"}
    assert all(list(r) == list(CHECK_FIELDS) for r in rows)
    assert by["own"]["verdict"] == "pass" and by["own"]["rel_error"] == 0.0
    lammps = by["lammps"]
    assert lammps["rel_error"] == pytest.approx(0.1, rel=1e-12)  # 1.2 / 12 over x = 2, 3, 4
    assert lammps["reference"] == pytest.approx(12.0) and lammps["value"] == pytest.approx(13.2)
    assert lammps["abs_error"] == pytest.approx(1.2)
    assert lammps["verdict"] == "fail" and "0.1" in lammps["reason"]
    assert lammps["reference_kind"] == "published:paper-2011"
    assert (lammps["variant"], lammps["observable"]) == ("figure=fig-part", "published:y")


def test_an_informative_curve_shows_its_error_but_never_fails():
    off = [(x, "yade", 2.0 * y) for x, y in zip(REF_X, REF_Y, strict=True)]
    (row,) = figure_checks(_summary([_score(informative=True, reason="micro-slip")], off))
    assert row["verdict"] == "not-comparable"
    assert row["rel_error"] == pytest.approx(1.0)
    assert "informative" in row["reason"] and "micro-slip" in row["reason"]


def test_a_part_with_one_point_is_not_comparable():
    (row,) = figure_checks(_summary([_score(x_min=3.5)], [(4.0, "own", 5.0), (1.0, "own", 2.0)]))
    assert row["verdict"] == "not-comparable" and "1 of its 1 points" in row["reason"]


def test_completing_a_completed_summary_recomputes_the_rows_instead_of_doubling_them():
    points = [(x, "own", 1.01 * y) for x, y in zip(REF_X, REF_Y, strict=True)]
    once = complete_summary(None, _summary([_score()], points))
    twice = complete_summary(None, once)
    published = [c for c in twice["checks"] if c["reference_kind"].startswith("published:")]
    assert len(published) == 1 and published[0]["verdict"] == "pass"


def test_a_score_survives_the_summary_round_trip():
    score = _score(x_max=2.5, match=0.2, informative=True, reason="why")
    figure = FigureDeclaration("fig", "t", "x", "y", ((1.0, "own", 2.0),), (), "c", (score,))
    assert FigureDeclaration.from_dict(figure.to_dict()) == figure


def test_a_completed_summary_with_scores_meets_the_schema():
    pytest.importorskip("jsonschema", reason="jsonschema is a test dependency")
    from comparisons.report import strict
    from comparisons.schema import validate_summary

    points = [(x, "own", 1.2 * y) for x, y in zip(REF_X, REF_Y, strict=True)]
    full = complete_summary(None, _summary([_score(x_max=3.0), _score(
        key="figure=fig-rest", x_min=3.0, informative=True, reason="why")], points))
    assert [c["verdict"] for c in full["checks"]] == ["fail", "not-comparable"]
    validate_summary(strict(full))


def test_two_points_of_one_engine_at_one_x_are_not_scored():
    points = [(x, "own", y) for x, y in zip(REF_X, REF_Y, strict=True)] + [(2.0, "own", 9.0)]
    (row,) = figure_checks(_summary([_score()], points))
    assert row["verdict"] == "not-comparable" and "different physics" in row["reason"]


def test_a_curve_without_finite_points_gives_a_reason_not_an_exception():
    points = [(x, "own", y) for x, y in zip(REF_X, REF_Y, strict=True)]
    nan = (math.nan,) * len(REF_X)
    (row,) = figure_checks(_summary([_score(y=nan)], points))
    assert row["verdict"] == "not-comparable" and "0 of its 5 points" in row["reason"]
    assert paired_points((), (), [1.0], [1.0])[0].size == 0


def test_a_pass_says_over_how_many_points():
    points = [(x, "own", y) for x, y in zip(REF_X, REF_Y, strict=True)] + [(9.0, "own", 1.0)]
    (row,) = figure_checks(_summary([_score()], points))
    assert row["verdict"] == "pass" and "over 5 points (6 in the part)" in row["reason"]


def test_a_curve_with_a_gap_survives_strict_json():
    import json

    from comparisons.report import strict

    score = _score(y=(1.0, math.nan, 3.0, 4.0, 5.0))
    figure = FigureDeclaration("fig", "t", "x", "y", ((1.0, "own", 2.0),), (), "", (score,))
    back = FigureDeclaration.from_dict(json.loads(json.dumps(strict(figure.to_dict()))))
    assert math.isnan(back.scores[0].y[1]) and back.scores[0].y[2] == 3.0


@pytest.mark.parametrize("change", [dict(key="fig"), dict(kind="theory"),
                                    dict(observable="y"), dict(y=(1.0,)),
                                    dict(tolerance=-0.1)])
def test_a_malformed_score_is_refused(change):
    with pytest.raises(ValueError):
        _score(**change)


def test_the_reports_lead_with_the_scores(tmp_path):
    from comparisons.report import write_reports

    points = [(x, e, f * y) for e, f in (("own", 1.0), ("lammps", 1.3))
              for x, y in zip(REF_X, REF_Y, strict=True)]
    write_reports(tmp_path, _summary([_score()], points), ["md", "html"])
    md = (tmp_path / "report.md").read_text()
    assert "### Against published curves" in md
    assert "| elastic_impact | fig-part | the paper's curve |" in md
    assert "30.000 % ✗" in md
    html = (tmp_path / "report.html").read_text()
    assert 'id="published-table"' in html and "Against published curves" in html


def test_a_failed_score_fails_the_command_that_ran_the_figures_engine():
    from workbench.planning import RunSpec
    from workbench.records import exit_status

    points = [(x, "lammps", 1.3 * y) for x, y in zip(REF_X, REF_Y, strict=True)]
    full = complete_summary(None, _summary([_score()], points))
    run = {"case": "elastic_impact", "variant": "default", "engine": "lammps", "status": "ok"}
    full["runs"] = [run]

    def spec(engine):
        return RunSpec("elastic_impact", "default", {}, engine, None)

    assert exit_status(full, [spec("lammps")]) == 1
    # a command that ran another engine only reports it
    assert exit_status(full, [spec("own")]) == 0


def test_a_matched_part_pairs_only_the_reference_points_inside_it():
    # x_min = 2.1 keeps the point at 2.2; the reference point at 2.0 is within match of it but
    # outside the part, so only the reference point at 3.0 (nearest point 2.8) is paired
    points = [(2.2, "own", 3.0), (2.8, "own", 4.0), (3.9, "own", 5.0)]
    (row,) = figure_checks(_summary([_score(x_min=2.1, match=0.3)], points))
    assert row["verdict"] == "pass" and "over 2 points (3 in the part)" in row["reason"]
