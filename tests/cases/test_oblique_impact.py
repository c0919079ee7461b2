"""The ``oblique_impact`` case: the impulse solution of a contact that slides throughout
(its invariants, its regime boundary), the references it gives in and out of that regime, and
the four real engines against it for a sphere on a wall with back-spin and top-spin and for the
mirrored pair of spheres."""

from __future__ import annotations

import json
import math

import pytest

from workbench.cases import get_case
from workbench.cases import oblique_impact as th
from workbench.errors import InputError

CASE = get_case("oblique_impact")
R, MU, E = 0.0025, 0.092, 0.98


# --- the impulse solution ----------------------------------------------------------------
@pytest.mark.parametrize("v_n, v_t, omega", [(2.0, 3.0, 0.0), (1.0, 2.5, -400.0),
                                             (3.0, 1.0, 1500.0), (0.5, -4.0, 100.0)])
def test_sliding_impact_keeps_the_angular_momentum_about_the_contact_point(v_n, v_t, omega):
    """Friction and the normal force act at the contact point: L = I ω + m R v_t (per unit
    mass, κ R² ω + R v_t) is the same after the impact, whatever the slip's direction."""
    s = th.sliding_impact(v_n, v_t, omega, R, MU, E)
    kappa = th.SOLID_SPHERE_INERTIA
    before = kappa * R * R * omega + R * v_t
    after = kappa * R * R * s.angular_velocity_rad_s + R * s.tangential_velocity_m_s
    assert after == pytest.approx(before, rel=1e-12, abs=1e-15)
    slip = v_t - R * omega
    # the tangential impulse is μ J_n against the slip, and the slip keeps its sign
    assert abs(v_t - s.tangential_velocity_m_s) == pytest.approx(MU * (1 + E) * v_n, rel=1e-12)
    assert math.copysign(1.0, v_t - s.tangential_velocity_m_s) == math.copysign(1.0, slip)
    if s.sliding_ratio >= 1.0:
        assert s.contact_velocity_m_s * slip >= 0.0


def test_the_slip_just_stops_at_the_end_of_contact_on_the_regime_boundary():
    v_n = 2.0
    v_c = 3.5 * MU * (1 + E) * v_n
    s = th.sliding_impact(v_n, v_c, 0.0, R, MU, E)
    assert s.sliding_ratio == pytest.approx(1.0, rel=1e-12)
    assert s.contact_velocity_m_s == pytest.approx(0.0, abs=1e-12)


def test_the_default_is_chung_ooi_test_4_at_45_degrees_in_gross_sliding():
    p = CASE.resolve({})
    assert (p["radius_m"], p["density_kg_m3"], p["youngs_modulus_Pa"], p["poisson_ratio"],
            p["friction"], p["restitution"], p["geometry"]) == (R, 4000.0, 3.8e11, 0.23, MU, E,
                                                                 "sphere_wall")
    speed = math.hypot(p["normal_velocity_m_s"], p["tangential_velocity_m_s"])
    assert speed == pytest.approx(3.9, rel=1e-12)
    refs = CASE.theory({})
    assert all(r.valid for r in refs.values())
    # tan 45° = 1 against the boundary 3.5 μ (1 + e) = 0.6376: ratio 1.568
    s = th.sliding_impact(p["normal_velocity_m_s"], p["tangential_velocity_m_s"], 0.0, R, MU, E)
    assert s.sliding_ratio == pytest.approx(1 / (3.5 * MU * (1 + E)), rel=1e-12)


def test_in_the_stick_regime_the_tangential_references_say_why_they_are_not_comparable():
    a = math.radians(10.0)
    refs = CASE.theory({"normal_velocity_m_s": str(3.9 * math.cos(a)),
                        "tangential_velocity_m_s": str(3.9 * math.sin(a))})
    for name in ("tangential_restitution", "rebound_angular_velocity_rad_s",
                 "contact_tangential_restitution", "rebound_angle_deg"):
        assert not refs[name].valid and "sliding ratio" in refs[name].reason
    assert refs["normal_restitution"].valid and refs["contact_time_s"].valid


def test_with_tension_allowed_the_tangential_references_say_why_they_do_not_hold():
    refs = CASE.theory({"tension_at_separation": "true", "damping_law": "standard",
                        "restitution": "0.6"})
    for name in ("tangential_restitution", "rebound_angular_velocity_rad_s", "rebound_angle_deg"):
        assert not refs[name].valid and "tension allowed" in refs[name].reason
    assert refs["normal_restitution"].valid
    # elastic, nothing pulls: the impulse solution holds with or without the clamp
    elastic = CASE.theory({"tension_at_separation": "true", "damping_law": "standard",
                           "restitution": "1.0"})
    assert elastic["rebound_angular_velocity_rad_s"].valid


def test_a_head_on_impact_has_no_tangential_restitution_but_a_valid_spin_reference():
    refs = CASE.theory({"tangential_velocity_m_s": "0.0"})
    assert not refs["tangential_restitution"].valid
    assert refs["rebound_angular_velocity_rad_s"].value == 0.0  # no slip, no friction


def test_the_mirrored_pair_starts_as_the_point_reflection_through_the_contact_point():
    sc = CASE.build({"geometry": "sphere_sphere", "angular_velocity_rad_s": "300.0"})
    a, b = sc.spheres
    assert b.position_m == tuple(-x for x in a.position_m)
    assert b.velocity_m_s == tuple(-v for v in a.velocity_m_s)
    assert b.angular_velocity_rad_s == a.angular_velocity_rad_s and not sc.walls


def test_a_zero_normal_speed_is_refused_naming_it():
    with pytest.raises(InputError) as info:
        CASE.resolve({"normal_velocity_m_s": "0"})
    assert info.value.field == "normal_velocity_m_s"


# --- the four engines --------------------------------------------------------------------
@pytest.mark.engine
@pytest.mark.slow
def test_every_engine_rebounds_as_the_impulse_solution_with_back_spin_and_top_spin(cli,
                                                                                   tmp_path):
    """Back-spin (ω = −800 rad/s, the slip grows) and top-spin (ω = +2000 rad/s, the slip runs
    backwards), on a wall and for the mirrored pair: every observable of every engine within
    its tolerance of the impulse solution, and of every other engine."""
    proc = cli("run", "oblique_impact", "--engine", "own", "--engine", "liggghts", "--engine",
               "yade", "--engine", "lammps", "--sweep", "geometry=sphere_wall,sphere_sphere",
               "--sweep", "angular_velocity_rad_s=-800,2000", "--out", str(tmp_path),
               timeout=900)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert len(summary["runs"]) == 16 and all(r["status"] == "ok" for r in summary["runs"])
    theory = [c for c in summary["checks"] if c["reference_kind"] == "theory"]
    assert len(theory) == 16 * len(CASE.observables)
    bad = [c for c in theory if c["verdict"] != "pass"]
    assert not bad, bad[:3]
    cross = [c for c in summary["checks"] if c["reference_kind"].startswith("engine:")]
    assert cross and all(c["verdict"] == "pass" for c in cross)
    # the top-spin runs slide backwards: the spin drops, the centre speeds up
    for r in summary["runs"]:
        if r["params"]["angular_velocity_rad_s"] == 2000.0:
            o = r["observables"]
            assert o["rebound_angular_velocity_rad_s"] < 2000.0
            assert o["rebound_tangential_velocity_m_s"] > r["params"]["tangential_velocity_m_s"]


def test_a_spin_the_impact_just_cancels_is_judged_on_the_change_of_spin():
    p = CASE.resolve({})
    step = 2.5 * MU * (1 + E) * p["normal_velocity_m_s"] / R
    params = {"angular_velocity_rad_s": str(-0.999 * step)}  # ω′ ≈ 0.001 Δω
    (ref,) = [r for k, r in CASE.theory(params).items() if k == "rebound_angular_velocity_rad_s"]
    assert abs(ref.value) < 0.002 * step
    tolerance = CASE.tolerance_for("rebound_angular_velocity_rad_s", params)
    assert tolerance.kind == "abs" and tolerance.value == pytest.approx(0.005 * step, rel=1e-3)
    # far from zero the same tolerance is 0.5 % of the value itself
    far = CASE.tolerance_for("rebound_angular_velocity_rad_s", {"angular_velocity_rad_s": "-1e5"})
    assert far.value == pytest.approx(0.005 * abs(-1e5 + step), rel=1e-9)


@pytest.mark.engine
def test_a_damped_mirrored_pair_meets_the_impulse_solution_on_own(cli, tmp_path):
    """At e = 0.6 the normal force is far from symmetric in time; aligning the pair's line of
    centres at the force's centroid, e t_c/(1+e), keeps the turn of the line out of the
    tangential impulse."""
    proc = cli("run", "oblique_impact", "--engine", "own", "--set", "geometry=sphere_sphere",
               "--set", "restitution=0.6", "--set", "friction=0.2", "--set",
               "tangential_velocity_m_s=4.0", "--set", "normal_velocity_m_s=1.5", "--out",
               str(tmp_path))
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    theory = {c["observable"]: c for c in summary["checks"] if c["reference_kind"] == "theory"}
    tangential = {k: c for k, c in theory.items() if k not in ("normal_restitution",
                                                                "contact_time_s")}
    assert all(c["verdict"] == "pass" for c in tangential.values()), tangential
    assert theory["tangential_restitution"]["rel_error"] < 1e-3
    # the spheres pass each other by (v_t t_c)²/(R δ_max) = 0.065 of the overlap: the head-on
    # normal references do not hold, and say why
    for name in ("normal_restitution", "contact_time_s"):
        assert theory[name]["verdict"] == "not-comparable"
        assert "pass each other" in theory[name]["reason"]


# --- a partner of its own: unequal spheres, a partner held at rest, opposite spins ------------
def test_the_pair_impulse_solution_reduces_to_the_mirrored_pair_and_keeps_the_slip_law():
    """Unequal spheres: sphere 1's v_t and ω change by m*/m times the wall formulas at the
    relative speed, the slip by 3.5 μ (1+e) v_n whatever the masses; the identical mirrored
    pair (relative speed 2 v_n, m*/m = 1/2) gives the per-sphere formulas."""
    v_n, v_t, omega = 1.0, 2.0, -300.0
    mirror = th.sliding_impact(2 * v_n, v_t, omega, R, MU, E,
                               contact_velocity_m_s=2 * (v_t - R * omega), mass_share=0.5)
    alone = th.sliding_impact(v_n, v_t, omega, R, MU, E)
    assert mirror.tangential_velocity_m_s == pytest.approx(alone.tangential_velocity_m_s)
    assert mirror.angular_velocity_rad_s == pytest.approx(alone.angular_velocity_rad_s)
    assert mirror.contact_velocity_m_s == pytest.approx(2 * alone.contact_velocity_m_s)
    share, slip = 0.3, 5.0
    s = th.sliding_impact(v_n, v_t, omega, R, MU, E, contact_velocity_m_s=slip,
                          mass_share=share)
    assert v_t - s.tangential_velocity_m_s == pytest.approx(share * MU * (1 + E) * v_n)
    assert slip - s.contact_velocity_m_s == pytest.approx(3.5 * MU * (1 + E) * v_n)


def test_partner_options_are_refused_on_a_wall_and_a_held_partner_cannot_spin():
    with pytest.raises(InputError) as info:
        CASE.resolve({"partner_radius_m": "0.01"})
    assert info.value.field == "partner_radius_m"
    with pytest.raises(InputError) as info:
        CASE.resolve({"geometry": "sphere_sphere", "partner_at_rest": "true",
                      "partner_angular_velocity_rad_s": "3"})
    assert info.value.field == "partner_angular_velocity_rad_s"


TEST8 = ("--set", "geometry=sphere_sphere", "--set", "partner_radius_m=0.5", "--set",
         "partner_at_rest=true", "--set", "radius_m=0.1", "--set", "density_kg_m3=2700",
         "--set", "youngs_modulus_Pa=7e10", "--set", "poisson_ratio=0.33", "--set",
         "friction=0.4", "--set", "normal_velocity_m_s=0.2")


@pytest.mark.engine
@pytest.mark.parametrize("setting", [
    # two unequal free spheres sliding throughout: R_p = 2R, a steel partner, back-spin
    ("--set", "geometry=sphere_sphere", "--set", "partner_radius_m=0.005", "--set",
     "partner_youngs_modulus_Pa=1.9e11", "--set", "partner_poisson_ratio=0.3", "--set",
     "partner_density_kg_m3=8000", "--set", "friction=0.2", "--set", "restitution=0.9",
     "--set", "normal_velocity_m_s=1.0", "--set", "tangential_velocity_m_s=2.0", "--set",
     "angular_velocity_rad_s=-300"),
    # Test 8's geometry, lightly damped: a spinning sphere onto one 5× its size held at rest
    (*TEST8, "--set", "restitution=0.97", "--set", "tangential_velocity_m_s=0.3", "--set",
     "angular_velocity_rad_s=21"),
    # Test 7: opposite spins, the surfaces roll on each other: no tangential impulse at all
    ("--set", "geometry=sphere_sphere", "--set", "radius_m=0.1", "--set",
     "density_kg_m3=8900", "--set", "youngs_modulus_Pa=1.2e11", "--set", "poisson_ratio=0.35",
     "--set", "friction=0.4", "--set", "restitution=0.5", "--set", "normal_velocity_m_s=0.2",
     "--set", "tangential_velocity_m_s=0", "--set", "angular_velocity_rad_s=8", "--set",
     "partner_angular_velocity_rad_s=-8")], ids=["unequal pair", "test 8", "test 7"])
def test_every_engine_meets_the_impulse_solution_with_a_partner_of_its_own(cli, tmp_path,
                                                                            setting):
    proc = cli("run", "oblique_impact", "--engine", "own", "--engine", "liggghts", "--engine",
               "yade", "--engine", "lammps", *setting, "--out", str(tmp_path), timeout=900)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert len(summary["runs"]) == 4 and all(r["status"] == "ok" for r in summary["runs"])
    theory = [c for c in summary["checks"] if c["reference_kind"] == "theory"]
    spin = [c for c in theory if c["observable"] == "rebound_angular_velocity_rad_s"]
    assert len(spin) == 4 and all(c["verdict"] == "pass" for c in spin)
    assert all(c["verdict"] in ("pass", "not-comparable") for c in theory)


def test_a_chung_ooi_figure_takes_each_engine_with_the_papers_input_only():
    """Test 4 runs at two angles on own and LIGGGHTS, plus own emulating LIGGGHTS's rule and a
    naive LIGGGHTS run at one of them: the figures (and their scores) hold one point per engine
    and angle, the native faithful ones."""
    from workbench.cases.published import CHUNG_OOI_MATERIALS, TEST4_SPEED_M_S

    _, modulus, poisson, density = CHUNG_OOI_MATERIALS[4][0]

    def run(engine, angle, y, **extra):
        theta = math.radians(angle)
        params = {"radius_m": 0.0025, "friction": 0.092, "restitution": 0.98,
                  "youngs_modulus_Pa": modulus, "poisson_ratio": poisson,
                  "density_kg_m3": density, "wall_poisson_ratio": poisson,
                  "normal_velocity_m_s": TEST4_SPEED_M_S * math.cos(theta),
                  "tangential_velocity_m_s": TEST4_SPEED_M_S * math.sin(theta), **extra}
        return {"engine": engine, "params": params,
                "observables": {"tangential_restitution": y}}

    runs = [run("own", 30.0, 0.68), run("own", 40.0, 0.78), run("liggghts", 30.0, 0.68),
            run("liggghts", 40.0, 0.78), run("own", 30.0, 0.1, tangential_rule="liggghts"),
            run("liggghts", 30.0, 0.1, translation="naive")]
    figures = {f.key: f for f in CASE.paper_figures(runs)}
    figure = figures[f"chung-ooi-test4-{modulus:g}-tangential_restitution".replace("+", "")]
    assert sorted((round(x), e, y) for x, e, y in figure.points) == [
        (30, "liggghts", 0.68), (30, "own", 0.68), (40, "liggghts", 0.78), (40, "own", 0.78)]
    (score,) = figure.scores
    assert (score.kind, score.observable) == ("published:chung-ooi-2011",
                                              "published:tangential_restitution")
    assert score.match == 0.5 and not score.informative
