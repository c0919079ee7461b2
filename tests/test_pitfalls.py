"""The pitfalls suite on the four real engines: every faithful run passes, each naive input
misses the physics by the amount its closed form predicts, and the suite exits 0.

The factors are derived, not measured: Hertz t_c ∝ (m*²/(R* E*² v))^{1/5} and
F_max ∝ (R* E*² m*³ v⁶)^{1/5}, so halving E* scales t_c by 2^{2/5}; R* = R/2 scales t_c by
2^{1/5}; m* × s scales t_c by s^{2/5} and F_max by s^{3/5}; the lecture's stiffness multiplies
E* by (1−ν)/(1−2ν) (two spheres) or (1−ν)/(2(1−2ν)) (sphere on a rigid wall); a Hooke spring
matched to the Hertz overlap lasts π δ_max/v and peaks at m* v²/δ_max = 0.8 F_max(Hertz)."""

from __future__ import annotations

import json
import math

import pytest

from comparisons.pitfalls import pitfall_rows, pitfall_summary
from own_solver import damping as own_damping
from workbench.cases import get_case
from workbench.engines import ENGINE_NAMES, get_engine
from workbench.suite import named_suite

pytestmark = [pytest.mark.engine, pytest.mark.slow]

IMPACT = get_case("elastic_impact")
DROP = get_case("restitution_drop")
#: The runs' own numerical error (dt ≤ t_c/100, interpolated crossings) is far below this.
RTOL = 2e-3


@pytest.fixture(scope="module")
def pitfalls(cli, tmp_path_factory):
    for name in ENGINE_NAMES:
        assert get_engine(name).available(), f"{name} is installed by make test's set-up"
    out = tmp_path_factory.mktemp("pitfalls")
    proc = cli("run", "--suite", "pitfalls", "--out", str(out), timeout=1500)
    summary = json.loads((out / "summary.json").read_text())
    rows = pitfall_rows(summary)
    return proc, summary, {(r["pitfall"], r["engine"], r["observable"]): r for r in rows}, out


def _ratio(rows, pitfall, engine, obs):
    r = rows[(pitfall, engine, obs)]
    return r["naive_value"] / r["reference"]


def test_the_suite_exits_0_with_every_faithful_run_passing(pitfalls):
    proc, summary, rows, out = pitfalls
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    variants = sum(len(vs) for _, vs in named_suite("pitfalls"))
    assert len(summary["runs"]) == 4 * variants == 4 * 12
    for r in rows.values():
        assert r["faithful_status"] == "ok" and r["faithful_verdict"] == "pass", r
    verdicts = {c["verdict"] for c in summary["checks"] if "translation=naive" not in c["variant"]}
    assert "fail" not in verdicts and "error" not in verdicts
    overview = pitfall_summary(list(rows.values()))
    assert overview["faithful_pass"]
    # the acceptance: at least four naive inputs off by > 1 % on at least three engines
    assert overview["n_pitfalls_off"] >= 4 and overview["n_engines_off"] >= 3
    report = (out / "report.md").read_text()
    assert "## Pitfalls" in report
    assert report.count("| elastic_impact |") >= 5 * 4


def test_naive_walls_are_off_by_the_factor_their_engine_rule_predicts(pitfalls, measured):
    _, _, rows, _ = pitfalls
    p = IMPACT.resolve({"geometry": "sphere_wall"})
    nu = p["poisson_ratio"]
    expected = {"liggghts": 2 ** 0.4, "lammps": 2 ** 0.4,  # E* halved
                "yade": 2 ** 0.2,  # R* = R/2 (default Wall)
                "own": ((1 - nu) / (2 * (1 - 2 * nu))) ** -0.4}  # the lecture's E*
    for engine, factor in expected.items():
        ratio = _ratio(rows, "wall-material", engine, "contact_time_s")
        measured(f"{engine} naive wall t_c / Hertz", ratio, factor)
        assert ratio == pytest.approx(factor, rel=RTOL), engine
        assert rows[("wall-material", engine, "contact_time_s")]["off"]
        assert rows[("wall-material", engine, "contact_time_s")]["engine_note"]


def test_the_lecture_stiffness_is_off_only_where_the_lecture_is_followed(pitfalls, measured):
    _, _, rows, _ = pitfalls
    nu = IMPACT.resolve({})["poisson_ratio"]
    stiffer = (1 - nu) / (1 - 2 * nu)
    ratio = _ratio(rows, "lecture-hertz", "own", "contact_time_s")
    measured("own lecture Hertz t_c / Hertz", ratio, stiffer ** -0.4)
    assert ratio == pytest.approx(stiffer ** -0.4, rel=RTOL)
    assert _ratio(rows, "lecture-hertz", "own", "max_normal_force_N") == pytest.approx(
        stiffer ** 0.4, rel=RTOL)
    for engine in ("liggghts", "yade", "lammps"):  # their manuals state Hertz
        assert not rows[("lecture-hertz", engine, "contact_time_s")]["off"], engine


def test_modelling_shortcuts_are_off_on_every_engine_by_their_closed_forms(pitfalls):
    _, summary, rows, _ = pitfalls
    p = IMPACT.resolve({})
    refs = IMPACT.theory(p)
    v_rel = 2 * p["velocity_m_s"]
    hooke_tc = math.pi * refs["max_overlap_m"].value / v_rel
    for engine in ENGINE_NAMES:
        assert rows[("hooke-from-hertz", engine, "contact_time_s")]["naive_value"] == \
            pytest.approx(hooke_tc, rel=RTOL)
        assert _ratio(rows, "hooke-from-hertz", engine, "max_normal_force_N") == \
            pytest.approx(0.8, rel=RTOL)
        assert _ratio(rows, "density-scaling", engine, "contact_time_s") == \
            pytest.approx(30 ** 0.4, rel=RTOL)
        assert _ratio(rows, "density-scaling", engine, "max_normal_force_N") == \
            pytest.approx(30 ** 0.6, rel=RTOL)
        step = rows[("step-above-critical", engine, "rebound_ratio")]
        assert step["naive_status"] == "unstable" and step["off"], engine
    unstable = [r for r in summary["runs"] if r["status"] == "unstable"]
    assert unstable and all(r.get("status_expected") for r in unstable)


def test_damping_pitfalls_give_the_clamped_and_the_unclamped_law(pitfalls, measured):
    _, _, rows, _ = pitfalls
    e = DROP.resolve({})["restitution"]
    inflated = float(own_damping.clamped_restitution(own_damping.zeta_from_restitution(e)))
    tol = rows[("standard-under-clamp", "own", "restitution_measured")]["tolerance"]
    for engine in ENGINE_NAMES:  # the standard ζ(e) under the clamp: 0.5503 for 0.5
        value = rows[("standard-under-clamp", engine, "restitution_measured")]["naive_value"]
        measured(f"{engine} standard law clamped", value, inflated)
        assert value == pytest.approx(inflated, rel=tol)
    for engine in ("liggghts", "lammps"):  # their default lets the dashpot pull: e itself
        row = rows[("default-tension", engine, "restitution_measured")]
        assert row["naive_value"] == pytest.approx(e, rel=tol) and row["off"]
        assert "limit" in row["engine_note"]


def test_global_damping_takes_the_rebound_its_closed_form_predicts(pitfalls, measured):
    _, _, rows, _ = pitfalls
    alpha = 0.2
    expected = float(own_damping.local_damping_restitution(alpha))
    for engine in ENGINE_NAMES:
        row = rows[("global-damping", engine, "rebound_ratio")]
        if not get_engine(engine).supports(IMPACT.build({"global_damping": str(alpha)})):
            assert row["naive_status"] == "unsupported" and not row["off"], engine
            continue
        measured(f"{engine} rebound under local damping 0.2", row["naive_value"], expected)
        assert row["naive_value"] == pytest.approx(expected, rel=RTOL) and row["off"], engine
