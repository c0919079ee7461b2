"""The named suites of ``workbench run --suite``: the Chung & Ooi suite's tests and parameters,
where its closed forms hold, bad suite names, and own_solver through the whole suite."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from workbench.cases import get_case
from workbench.cases.published import CHUNG_OOI_MATERIALS
from workbench.suite import chung_ooi_suite, default_suite, named_suite

OBLIQUE = get_case("oblique_impact")


def _variants(case_name):
    return [get_case(case_name).resolve(v) for c, vs in chung_ooi_suite() if c == case_name
            for v in vs]


def test_the_chung_ooi_suite_holds_tests_1_to_6_on_both_materials_with_the_papers_numbers():
    impacts = _variants("elastic_impact")
    assert [(p["geometry"], p["youngs_modulus_Pa"], p["velocity_m_s"]) for p in impacts] == [
        ("sphere_sphere", 4.8e10, 10.0), ("sphere_sphere", 2.0e10, 10.0),
        ("sphere_wall", 7.0e10, 0.2), ("sphere_wall", 4.0e10, 0.2)]
    drops = _variants("restitution_drop")
    assert sorted({p["restitution"] for p in drops}) == [0.2, 0.4, 0.6, 0.8, 1.0]
    assert {p["youngs_modulus_Pa"] for p in drops} == {3.8e11, 1.0e11}
    oblique = _variants("oblique_impact")
    assert len(oblique) == 2 * 13 + 2 * 11 + 2 * 9 + 2 * 9 + 2 * 9
    for test, materials in CHUNG_OOI_MATERIALS.items():
        for _, e, nu, rho in materials:
            runs = {1: impacts[:2], 2: impacts[2:], 3: drops}.get(test, oblique)
            assert any((p["youngs_modulus_Pa"], p["poisson_ratio"], p["density_kg_m3"])
                       == (e, nu, rho) for p in runs), (test, e)
    test4 = [p for p in oblique if p["friction"] == 0.092]
    speeds = {round(math.hypot(p["normal_velocity_m_s"], p["tangential_velocity_m_s"]), 9)
              for p in test4}
    assert speeds == {3.9}


def _sliding(p):
    return OBLIQUE.theory(p)["rebound_tangential_velocity_m_s"].valid


def test_the_sliding_references_hold_beyond_each_tests_regime_boundary_only():
    """Test 4: tan θ ≥ 3.5 μ (1+e), θ ≥ 32.5°; Test 5: ψ₁ ≥ 3.5 (1+e) = 7; Tests 6 and 8:
    X ≤ 1; Test 7 everywhere (no slip, no tangential impulse: exact)."""
    for p in _variants("oblique_impact"):
        slip = OBLIQUE.slip(p)
        if p["partner_angular_velocity_rad_s"] is not None:  # Test 7: the surfaces roll
            assert slip == 0.0 and _sliding(p)
            continue
        v_n = p["normal_velocity_m_s"]  # on a wall, or onto the partner held at rest
        ratio = abs(slip) / (3.5 * p["friction"] * (1 + p["restitution"]) * v_n)
        if abs(ratio - 1.0) > 1e-9:  # Test 6's X = 1 sits on the boundary
            assert _sliding(p) == (ratio > 1.0), p


def test_a_soft_sphere_leaves_its_spin_to_the_engines_lever_arms():
    """Polyethylene in Test 5 overlaps by 2.7 % of R: R, R − δ/2 and R − δ put the spin-up 2 %
    apart, so the spin references say so; the centre's rebound is still judged."""
    soft = [p for p in _variants("oblique_impact") if p["youngs_modulus_Pa"] == 1.0e9
            and p["tangential_velocity_m_s"] == 21.0][0]
    refs = OBLIQUE.theory(soft)
    assert refs["rebound_tangential_velocity_m_s"].valid
    assert not refs["rebound_angular_velocity_rad_s"].valid
    assert "lever arms" in refs["rebound_angular_velocity_rad_s"].reason


def test_the_default_suite_is_the_named_default():
    assert named_suite("default") == default_suite()


@pytest.mark.parametrize("args", [("--suite", "nope"), ("--suite", "chung-ooi",
                                                          "elastic_impact")])
def test_a_bad_suite_request_is_refused_naming_the_option_and_writes_nothing(cli, tmp_path,
                                                                             args):
    proc = cli("run", *args, "--out", str(tmp_path / "out"))
    assert proc.returncode == 2
    assert "--suite" in proc.stderr
    assert not (tmp_path / "out").exists()


def test_own_runs_the_chung_ooi_suite_and_meets_every_closed_form(cli, tmp_path, measured):
    """Tests 1–6 on own_solver: every theory check passes or says why it is not comparable,
    and the Test 4 rows meet the published curves (tests/cases/test_tangential_rules.py)."""
    proc = cli("run", "--suite", "chung-ooi", "--engine", "own", "--out", str(tmp_path),
               timeout=1200)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert len(summary["runs"]) == 116 and all(r["status"] == "ok" for r in summary["runs"])
    theory = [c for c in summary["checks"] if c["reference_kind"] == "theory"]
    passed = [c for c in theory if c["verdict"] == "pass"]
    measured("theory checks passed", len(passed), len(theory))
    assert all(c["verdict"] in ("pass", "not-comparable") and (c["verdict"] == "pass"
                                                               or c["reason"]) for c in theory)
    assert len(passed) > 400
    # the report draws Tests 4, 5, 6 and 8 as the paper does, over the published curves
    (oblique,) = [c for c in summary["cases"] if c["name"] == "oblique_impact"]
    figures = {f["key"]: f for f in oblique["figures"]}
    assert len(figures) == 13
    test6 = figures["chung-ooi-test6-7e10-contact_tangential_restitution"]
    assert test6["curves"][0]["style"] == "published" and len(test6["points"]) == 9
    # in gross sliding (X < 1) own's β is the impulse solution's −1 + X, and the published
    # curve's within the 10 % Kratos scores the sliding parts with
    curve = test6["curves"][0]
    for x, _, beta in test6["points"]:
        if x < 0.9:
            assert beta == pytest.approx(-1.0 + x, abs=0.005)
            assert beta == pytest.approx(float(np.interp(x, curve["x"], curve["y"])),
                                         rel=0.10)
    # every figure scored as Kratos scores it: Test 4 (one score per figure) judged on the
    # oxide, informative on the alloy; Tests 5, 6 and 8 judged on the sliding part,
    # informative on the stick part
    published = {c["variant"]: c for c in summary["checks"]
                 if c["reference_kind"] == "published:chung-ooi-2011"}
    assert len(published) == 6 + 2 * 7
    assert all(c["engine"] == "own" and c["tolerance_kind"] == "rel" for c in published.values())
    oxide = [c for v, c in published.items() if v.startswith("figure=chung-ooi-test4-3.8e11")]
    assert len(oxide) == 3 and all(c["verdict"] == "pass" for c in oxide)
    assert max(c["rel_error"] for c in oxide) < 0.02
    sliding = [c for v, c in published.items() if v.endswith("-sliding")]
    assert len(sliding) == 7 and all(c["verdict"] == "pass" for c in sliding), sliding
    stick = [c for v, c in published.items() if v.endswith("-stick")]
    assert all(c["verdict"] == "pass" or "informative" in c["reason"] for c in stick)
    # Test 5's recoil at small ψ₁ is far from the finite-element curve (docs/theory.md)
    assert published["figure=chung-ooi-test5-2.08e11-normalised_recoil-stick"][
        "rel_error"] > 0.2
    measured("worst published error, sliding parts", max(c["rel_error"] for c in sliding), 0.0)
    html = (tmp_path / "report.html").read_text()
    assert "every engine over the reference curves" in html
    assert "Scored against Chung &amp; Ooi 2011: Steel, sliding part ψ₁ ≥ 7" in html
