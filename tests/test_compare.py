"""``workbench compare BASE NEW``: runs matched by (case, variant, engine), each observable's
change against the case's tolerance; exit 1 naming an observable moved beyond it."""

from __future__ import annotations

import json
import shutil

import pytest

from comparisons.compare import compare_summaries


@pytest.fixture(scope="module")
def base(tmp_path_factory, cli):
    out = tmp_path_factory.mktemp("compare") / "base"
    proc = cli("run", "elastic_impact", "--engine", "own", "--sweep",
                   "velocity_m_s=1.0,3.0", "--out", str(out))
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    return out


def _moved(base, tmp_path, factor):
    new = tmp_path / "new"
    shutil.copytree(base, new)
    summary = json.loads((new / "summary.json").read_text())
    run = summary["runs"][1]
    run["observables"]["contact_time_s"] *= factor
    (new / "summary.json").write_text(json.dumps(summary))
    return new, run["variant"]


def test_a_directory_compared_with_itself_has_moved_nothing(cli, base):
    proc = cli("compare", str(base), str(base), "--format", "json")
    assert proc.returncode == 0, proc.stderr
    rows = json.loads(proc.stdout)
    assert rows and all(r["verdict"] in ("pass", "not-comparable") for r in rows)
    assert sum(r["verdict"] == "pass" for r in rows) >= 8


def test_an_observable_moved_5_percent_fails_and_is_named(cli, base, tmp_path):
    new, variant = _moved(base, tmp_path, 1.05)
    proc = cli("compare", str(base), str(new))
    assert proc.returncode == 1
    assert "contact_time_s" in proc.stdout and variant in proc.stdout
    assert "1 moved beyond the tolerance" in proc.stdout
    junit = cli("compare", str(base), str(new), "--format", "junit").stdout
    assert junit.count("<failure") == 1


def test_a_move_inside_the_tolerance_passes(base, tmp_path):
    """elastic_impact's contact time tolerance is 1 %: 0.2 % passes."""
    new, _ = _moved(base, tmp_path, 1.002)
    rows = compare_summaries(json.loads((base / "summary.json").read_text()),
                             json.loads((new / "summary.json").read_text()))
    (row,) = [r for r in rows if r["observable"] == "contact_time_s" and r["rel_change"]]
    assert row["verdict"] == "pass" and row["rel_change"] == pytest.approx(0.002, rel=1e-6)


def test_a_run_lost_or_added_is_not_a_move_but_a_status_change_is(base):
    summary = json.loads((base / "summary.json").read_text())
    fewer = {**summary, "runs": summary["runs"][:1]}
    rows = compare_summaries(summary, fewer)
    assert any(r["verdict"] == "not-comparable" and "only in BASE" in r["reason"] for r in rows)
    broken = {**summary, "runs": [summary["runs"][0], {**summary["runs"][1], "status": "error",
                                                       "reason": "exit code 1"}]}
    rows = compare_summaries(summary, broken)
    assert [r["verdict"] for r in rows if "status ok in BASE" in r["reason"]] == ["fail"]


def test_a_directory_without_a_summary_is_bad_input(cli, base, tmp_path):
    proc = cli("compare", str(base), str(tmp_path / "nothing"))
    assert proc.returncode == 2 and "summary.json" in proc.stderr


def _score(verdict, error, tolerance=0.05):
    return {"case": "oblique_impact", "variant": "figure=chung-ooi-test4", "engine": "yade",
            "observable": "published:tangential_restitution",
            "reference_kind": "published:chung-ooi-2011", "rel_error": error,
            "tolerance": tolerance, "tolerance_kind": "rel", "verdict": verdict}


@pytest.mark.parametrize("before, after, moved", [
    (("pass", 0.011), ("pass", 0.012), False),  # within its tolerance
    (("pass", 0.049), ("fail", 0.051), True),  # a small change, but from pass to fail
    (("pass", 0.001), ("pass", 0.049), False),
    (("fail", 0.30), ("fail", 0.20), True),  # better, but by more than the tolerance
])
def test_a_published_score_is_compared_by_its_error(before, after, moved):
    base = {"runs": [], "checks": [_score(*before)]}
    new = {"runs": [], "checks": [_score(*after)]}
    (row,) = compare_summaries(base, new)
    assert (row["base"], row["new"]) == (before[1], after[1])
    assert (row["verdict"] == "fail") is moved
    assert row["variant"] == "figure=chung-ooi-test4"


def test_a_published_score_in_one_summary_only_is_not_comparable():
    (row,) = compare_summaries({"runs": [], "checks": [_score("pass", 0.01)]},
                               {"runs": [], "checks": []})
    assert row["verdict"] == "not-comparable" and "only in BASE" in row["reason"]
