"""Curve agreement: resampling on the common time range, normalised errors, Check rows."""

from __future__ import annotations

import math

import numpy as np
import pytest

from comparisons.checks import CHECK_FIELDS
from comparisons.curves import curve_checks, curve_error, run_series
from comparisons.declarations import Focus


def test_a_scaled_curve_has_the_scale_as_both_errors():
    t = np.linspace(0.0, 1.0, 101)
    err = curve_error(t, 1.02 * np.sin(np.pi * t), t, np.sin(np.pi * t))
    assert err.max_norm == pytest.approx(0.02, rel=1e-9)
    assert err.l2_norm == pytest.approx(0.02, rel=1e-9)
    assert err.max_abs_b == pytest.approx(1.0, rel=1e-6)


def test_an_offset_curve_uses_max_of_the_reference():
    t = np.linspace(0.0, 1.0, 11)
    err = curve_error(t, t, t, t + 0.1)
    assert err.max_abs_diff == pytest.approx(0.1)
    assert err.max_norm == pytest.approx(0.1 / 1.1)
    rms_b = math.sqrt(np.mean((np.linspace(0, 1, 11) + 0.1) ** 2))
    assert err.l2_norm == pytest.approx(0.1 / rms_b)


def test_only_the_overlap_of_the_time_ranges_is_compared():
    ta = np.concatenate([np.linspace(0.0, 0.49, 50), np.linspace(0.5, 1.0, 51)])
    tb = np.concatenate([np.linspace(0.5, 1.0, 26), np.linspace(1.02, 2.0, 50)])
    # the same t^2 on [0.5, 1] (sampled on different grids); wildly different outside it
    a = np.where(ta < 0.5, 100.0, ta**2)
    b = np.where(tb > 1.0, -100.0, tb**2)
    err = curve_error(ta, a, tb, b)
    assert (err.t0, err.t1) == (0.5, 1.0)
    assert err.max_norm < 1e-3  # only interpolation error of t^2 on the two grids
    assert curve_error(ta, a, tb + 5.0, b) is None


def test_linear_interpolation_is_exact_for_linear_curves_on_different_grids():
    ta = np.linspace(0.0, 1.0, 7)
    tb = np.sort(np.random.default_rng(1).uniform(0.0, 1.0, 50))
    tb[0], tb[-1] = 0.0, 1.0
    err = curve_error(ta, 3 * ta + 1, tb, 3 * tb + 1)
    assert err.max_abs_diff < 1e-12


def _curve(rows, engine, obs, ref):
    found = [r for r in rows if (r["case"], r["engine"], r["observable"], r["reference_kind"])
             == ("elastic_impact", engine, obs, f"engine:{ref}")]
    assert len(found) == 1
    return found[0]


def test_a_force_curve_five_percent_high_fails_while_its_kinematics_pass(disagreeing_results):
    out, summary = disagreeing_results
    rows = curve_checks(summary, out)
    impact = {r["observable"] for r in rows if r["case"] == "elastic_impact"}
    assert impact == {"curve:fz_N(t)", "curve:overlap_m(t)", "curve:vz_m_s(t)"}
    f = _curve(rows, "yade", "curve:fz_N(t)", "own")
    assert f["verdict"] == "fail"
    assert f["rel_error"] == pytest.approx(0.05, rel=1e-9)
    assert f["value"] == pytest.approx(1.05 * f["reference"])
    assert (f["tolerance"], f["tolerance_kind"]) == (0.01, "rel")
    assert "L2 error 5.000%" in f["reason"]
    for obs in ("curve:overlap_m(t)", "curve:vz_m_s(t)"):
        r = _curve(rows, "yade", obs, "own")
        assert r["verdict"] == "pass" and r["rel_error"] == 0.0
    for r in rows:
        assert tuple(r) == CHECK_FIELDS


def test_curves_against_an_unsupported_engine_are_not_comparable(results):
    out, summary = results
    rows = curve_checks(summary, out)
    r = _curve(rows, "own", "curve:fz_N(t)", "lammps")
    assert r["verdict"] == "not-comparable" and "lammps" in r["reason"]
    assert _curve(rows, "lammps", "curve:fz_N(t)", "own")["verdict"] == "unsupported"


def test_a_missing_run_directory_is_not_comparable_with_the_path(results):
    out, summary = results
    for run in summary["runs"]:
        if run["case"] == "elastic_impact" and run["engine"] == "liggghts":
            run["run_dir"] = str(out / "runs" / "gone")
    r = _curve(curve_checks(summary, out), "own", "curve:fz_N(t)", "liggghts")
    assert r["verdict"] == "not-comparable" and "gone" in r["reason"]


def test_a_moved_results_directory_still_finds_its_runs(tmp_path):
    from synthetic_results import build_results

    out = tmp_path / "a"
    summary = build_results(out)
    moved = tmp_path / "b"
    out.rename(moved)
    rows = curve_checks(summary, moved)
    assert _curve(rows, "own", "curve:fz_N(t)", "liggghts")["verdict"] == "pass"


def _scenario(**kw):
    base = {"spheres": [{"id": 1, "position_m": [0, 0, 0.011], "radius_m": 0.01,
                         "velocity_m_s": [0, 0, -1], "density_kg_m3": 1000, "fixed": False,
                         "material": "m"}],
            "walls": [], "bonds": [], "loads": [], "gravity_m_s2": [0, 0, 0]}
    base.update(kw)
    return base


def test_a_sphere_pair_measures_overlap_from_both_positions():
    import pandas as pd

    sc = _scenario(spheres=[
        {"id": 1, "position_m": [0, 0, 0.0105], "radius_m": 0.01, "velocity_m_s": [0, 0, -1],
         "density_kg_m3": 1000, "fixed": False, "material": "m"},
        {"id": 2, "position_m": [0, 0, -0.0105], "radius_m": 0.01, "velocity_m_s": [0, 0, 1],
         "density_kg_m3": 1000, "fixed": False, "material": "m"}])
    t = np.array([0.0, 1.0, 2.0])
    z1 = np.array([0.0105, 0.0095, 0.0105])
    rows = []
    for i, z in ((1, z1), (2, -z1)):
        for k in range(3):
            rows.append({"t_s": t[k], "id": i, "x_m": 0.0, "y_m": 0.0, "z_m": z[k],
                         "vx_m_s": 0.0, "vy_m_s": 0.0, "vz_m_s": 0.0, "fx_N": 0.0, "fy_N": 0.0,
                         "fz_N": 0.0})
    up = (0.0, 0.0, 1.0)
    series = {s.name: s for s in run_series(pd.DataFrame(rows), sc, Focus(1, up, up,
                                                                         partner_id=2))}
    assert np.allclose(series["curve:overlap_m(t)"].y, [0.0, 0.001, 0.0])
    assert "curve:fz_N(t)" in series


def test_a_variant_without_a_declared_focus_gets_no_curve_rows(results):
    """comparisons draws and compares only what the case declares: no focus, no curves."""
    out, summary = results
    for case in summary["cases"]:
        if case["name"] == "elastic_impact":
            case["variants"][0]["focus"] = None
    rows = curve_checks(summary, out)
    assert not any(r["case"] == "elastic_impact" for r in rows)
    assert any(r["case"] == "bonded_beam_break" for r in rows)


def test_a_focus_declared_not_comparable_gives_not_comparable_rows_with_its_reason(results):
    out, summary = results
    for case in summary["cases"]:
        if case["name"] == "elastic_impact":
            case["variants"][0]["focus"]["not_comparable"] = "a chaotic bed"
    rows = [r for r in curve_checks(summary, out) if r["case"] == "elastic_impact"
            and r["engine"] != "lammps" and "lammps" not in r["reference_kind"]]
    assert rows and all(r["verdict"] == "not-comparable" and r["reason"] == "a chaotic bed"
                        for r in rows)


def test_a_single_sample_offset_at_a_discontinuity_passes_but_a_two_percent_curve_fails():
    """The verdict uses the L2 error: one sample of 400 that differs by 3 % where a force jumps
    is not a disagreement of the curves; a curve 2 % off throughout is."""
    t = np.linspace(0.0, 1.0, 400)
    b = np.where(t > 0.1, np.sin(np.pi * (t - 0.1) / 0.9) + 0.5, 0.0)
    a = b.copy()
    k = int(np.argmax(t > 0.1))
    a[k] *= 1.0 + 0.03 / b[k] * b.max()
    spike = curve_error(t, a, t, b)
    assert spike.max_norm == pytest.approx(0.03, rel=1e-6) and spike.l2_norm < 0.003
    off = curve_error(t, 1.02 * b, t, b)
    assert off.l2_norm == pytest.approx(0.02, rel=1e-9)
