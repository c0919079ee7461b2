"""Cross-engine checks: every engine against every other, the case's tolerance, reasons carried."""

from __future__ import annotations

import pytest
from synthetic_results import F_MAX, YADE_NOT_COMPARABLE, build_results

from comparisons.checks import CHECK_FIELDS
from comparisons.pairwise import cross_engine_checks
from comparisons.report import complete_summary


def _row(rows, case, engine, obs, ref):
    found = [r for r in rows if (r["case"], r["engine"], r["observable"], r["reference_kind"])
             == (case, engine, obs, f"engine:{ref}")]
    assert len(found) == 1, found
    return found[0]


def test_every_row_has_exactly_the_design_fields(results):
    _, summary = results
    rows = cross_engine_checks(summary)
    assert rows
    for r in rows:
        assert tuple(r) == CHECK_FIELDS
        assert r["verdict"] == "pass" or r["reason"]


def test_one_row_per_case_variant_engine_observable_and_reference_engine(results):
    _, summary = results
    rows = cross_engine_checks(summary)
    # elastic_impact: 4 engines, 4 observables -> 4*3*4; restitution sweep: 3 variants x 2
    # engines x 2 observables; bonded beam: 2 engines x 3 observables; slope: 1 engine -> 0
    assert len(rows) == 4 * 3 * 4 + 3 * 2 * 2 + 2 * 3
    keys = [(r["case"], r["variant"], r["engine"], r["observable"], r["reference_kind"])
            for r in rows]
    assert len(set(keys)) == len(keys)


def test_agreeing_engines_pass_with_the_theory_tolerance(results):
    _, summary = results
    r = _row(cross_engine_checks(summary), "elastic_impact", "liggghts", "max_normal_force_N",
             "own")
    assert r["verdict"] == "pass"
    assert r["abs_error"] == 0.0 and r["rel_error"] == 0.0
    assert (r["tolerance"], r["tolerance_kind"]) == (0.005, "rel")  # the case's, not 1 %


def test_a_disagreeing_engine_fails_with_its_numbers(disagreeing_results):
    _, summary = disagreeing_results
    rows = cross_engine_checks(summary)
    r = _row(rows, "elastic_impact", "yade", "max_normal_force_N", "own")
    assert r["verdict"] == "fail"
    assert r["value"] == pytest.approx(1.05 * r["reference"])
    assert r["reference"] == pytest.approx(F_MAX, rel=1e-3)
    assert r["rel_error"] == pytest.approx(0.05, rel=1e-9)
    assert r["abs_error"] == pytest.approx(0.05 * r["reference"], rel=1e-9)
    assert "yade vs own" in r["reason"] and "0.005" in r["reason"]
    back = _row(rows, "elastic_impact", "own", "max_normal_force_N", "yade")
    assert back["verdict"] == "fail"
    assert back["rel_error"] == pytest.approx(0.05 / 1.05, rel=1e-9)
    # positions were not perturbed: the overlap still agrees
    assert _row(rows, "elastic_impact", "yade", "max_overlap_m", "own")["verdict"] == "pass"


def test_an_unsupported_reference_engine_is_not_comparable_with_its_reason(results):
    _, summary = results
    rows = cross_engine_checks(summary)
    r = _row(rows, "elastic_impact", "own", "contact_time_s", "lammps")
    assert r["verdict"] == "not-comparable"
    assert "lammps" in r["reason"] and "unsupported" in r["reason"]
    assert "no wall material of that kind" in r["reason"]
    assert r["reference"] is None and r["value"] is not None


def test_the_unsupported_engine_own_rows_are_unsupported(results):
    _, summary = results
    r = _row(cross_engine_checks(summary), "elastic_impact", "lammps", "contact_time_s", "own")
    assert r["verdict"] == "unsupported" and "no wall material" in r["reason"]


def test_a_not_comparable_theory_check_carries_its_reason_to_both_directions(results):
    _, summary = results
    rows = cross_engine_checks(summary)
    for eng, ref in (("own", "yade"), ("yade", "own")):
        r = _row(rows, "bonded_beam_break", eng, "broken_bond_index", ref)
        assert r["verdict"] == "not-comparable"
        assert YADE_NOT_COMPARABLE in r["reason"] and r["reason"].startswith("yade")
    assert _row(rows, "bonded_beam_break", "own", "tip_deflection_m", "yade")["verdict"] \
        == "pass"


def test_a_missing_value_fails_once_on_the_engine_that_lacks_it(results):
    _, summary = results
    for run in summary["runs"]:
        if run["case"] == "elastic_impact" and run["engine"] == "liggghts":
            run["observables"]["rebound_ratio"] = None
    rows = cross_engine_checks(summary)
    lacking = _row(rows, "elastic_impact", "liggghts", "rebound_ratio", "own")
    assert lacking["verdict"] == "fail" and "no finite value" in lacking["reason"]
    other = _row(rows, "elastic_impact", "own", "rebound_ratio", "liggghts")
    assert other["verdict"] == "not-comparable"


def test_without_any_theory_check_the_default_tolerance_applies(results):
    _, summary = results
    summary["checks"] = [c for c in summary["checks"] if c["case"] != "restitution_drop"]
    rows = [r for r in cross_engine_checks(summary) if r["variant"] == "restitution=0.5"]
    r = _row(rows, "restitution_drop", "own", "contact_time_s", "liggghts")
    assert (r["tolerance"], r["tolerance_kind"]) == (0.01, "rel")


def test_an_abs_tolerance_is_used_as_abs(results):
    _, summary = results
    for run in summary["runs"]:
        if run["case"] == "bonded_beam_break" and run["engine"] == "own":
            run["observables"]["broken_bond_index"] = 1.0
    summary["checks"] = [c for c in summary["checks"] if not (
        c["case"] == "bonded_beam_break" and c["observable"] == "broken_bond_index"
        and c["engine"] == "yade")]
    r = _row(cross_engine_checks(summary), "bonded_beam_break", "own", "broken_bond_index",
             "yade")
    assert r["tolerance_kind"] == "abs" and r["verdict"] == "fail"
    assert r["abs_error"] == 1.0 and r["rel_error"] is None  # reference 0


def test_completing_a_summary_twice_does_not_duplicate_rows(tmp_path):
    out = tmp_path / "r"
    summary = build_results(out)
    once = complete_summary(out, summary)
    twice = complete_summary(out, once)
    assert len(once["checks"]) == len(twice["checks"]) > len(summary["checks"])
    assert len(summary["checks"]) == sum(1 for c in once["checks"]
                                         if not c["reference_kind"].startswith("engine:"))


def _rule_run(engine, rule, spin, history="displacement", native=True):
    from own_solver.tangential import rule_parameters

    return {"case": "oblique_impact", "variant": "stick", "engine": engine, "status": "ok",
            "observables": {"rebound_angular_velocity_rad_s": spin},
            "native_parameters": rule_parameters(rule, history) if native else {}}


def _rule_check(engine):
    from comparisons.pairwise import RULE_KIND

    return {"case": "oblique_impact", "variant": "stick", "engine": engine,
            "observable": "rebound_angular_velocity_rad_s", "value": None, "reference": None,
            "reference_kind": RULE_KIND, "tolerance": 0.005, "tolerance_kind": "rel",
            "verdict": "not-comparable", "reason": "the contact point sticks"}


def test_a_rule_dependent_observable_is_compared_between_runs_of_one_rule_only():
    """theory:rule: two runs naming the same tangential rule are compared (and can fail); runs
    of different rules are not-comparable with each differing part named; a run that names no
    rule is not-comparable, saying so."""
    from own_solver.tangential import DEFAULT_RULE, TangentialRule

    spring = TangentialRule(cap="spring", frame="project", limit="sampled")
    runs = [_rule_run("own", spring, 16.854), _rule_run("liggghts", spring, 16.851),
            _rule_run("own-b", spring, 17.5), _rule_run("yade", DEFAULT_RULE, 18.3, "force"),
            _rule_run("lammps", spring, 16.85, native=False)]
    summary = {"runs": runs, "checks": [_rule_check(r["engine"]) for r in runs]}
    rows = cross_engine_checks(summary)
    obs = "rebound_angular_velocity_rad_s"
    assert _row(rows, "oblique_impact", "own", obs, "liggghts")["verdict"] == "pass"
    assert _row(rows, "oblique_impact", "own-b", obs, "liggghts")["verdict"] == "fail"
    differ = _row(rows, "oblique_impact", "own", obs, "yade")
    assert differ["verdict"] == "not-comparable"
    assert differ["reason"].startswith("own: the contact point sticks; own and yade run "
                                       "different tangential rules: ")
    assert differ["reason"].endswith("history displacement vs force, cap spring vs together, "
                                     "frame project vs rotate, friction limit sampled vs "
                                     "weighted")  # the levers agree: not named
    silent = _row(rows, "oblique_impact", "own", obs, "lammps")
    assert silent["verdict"] == "not-comparable"
    assert "lammps does not name its tangential rule" in silent["reason"]
    both = cross_engine_checks({"runs": [runs[4], {**runs[4], "engine": "lammps-b"}],
                                "checks": [_rule_check("lammps"), _rule_check("lammps-b")]})
    assert [r["verdict"] for r in both] == ["not-comparable"] * 2
    assert [r["reason"].split("; ")[-1] for r in both] == [
        "lammps and lammps-b do not name their tangential rules",
        "lammps-b and lammps do not name their tangential rules"]
