"""LAMMPS adapter: rendered inputs (golden), native parameters, support, and real-engine physics
against closed forms (physics.md sections 1, 2, 4, 5).

Regenerate the golden inputs with ``WORKBENCH_REGEN_GOLDEN=1``.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest
from golden_compare import check_golden

from own_solver.materials import contact_moduli
from workbench import damping
from workbench.engines.lammps import LammpsEngine, lammps_moduli, load_expression, partner_material
from workbench.errors import InputError, UnstableRun
from workbench.scenario import (
    Bond,
    BondMaterial,
    Capillary,
    ContactLaw,
    Load,
    Material,
    Scenario,
    Sphere,
    Wall,
)


def effective_modulus(e1, nu1, e2, nu2):
    return contact_moduli(e1, nu1, e2, nu2)[0]


def effective_shear_modulus(e1, nu1, e2, nu2):
    return contact_moduli(e1, nu1, e2, nu2)[1]

GOLDEN = Path(__file__).parent / "golden" / "lammps"
TIMINGS: dict[str, float] = {}

# Glass-like sphere on a rigid wall (engines.md section 7's check): R = 4 mm, E = 70 GPa.
R, RHO, E, NU = 0.004, 2500.0, 7.0e10, 0.28
GLASS = Material("glass", E, NU)
RIGID = Material("rigid", math.inf, NU)
FLOOR = Wall(-1, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), "rigid")


@pytest.fixture(scope="module")
def engine() -> LammpsEngine:
    return LammpsEngine()


def hertz_theory(e_star: float, r_star: float, m_star: float, v: float) -> dict[str, float]:
    """physics.md section 1: delta_max, F_max, t_c of an elastic Hertz impact at speed v."""
    delta = (15.0 * m_star * v * v / (16.0 * e_star * math.sqrt(r_star))) ** 0.4
    return {"delta": delta, "force": 4.0 / 3.0 * e_star * math.sqrt(r_star) * delta**1.5,
            "tc": 2.86827 * (m_star**2 / (r_star * e_star**2 * v)) ** 0.2}


def sphere(i, pos, vel=(0.0, 0.0, 0.0), fixed=False, radius=R, material="glass", omega=(0, 0, 0)):
    return Sphere(i, pos, radius, RHO, material, velocity_m_s=vel, fixed=fixed,
                  angular_velocity_rad_s=omega)


def wall_impact(restitution=1.0, law="clamp_corrected", tension=False, v=1.0, steps_per_tc=200,
                wall=FLOOR, materials=(GLASS, RIGID), gravity=(0.0, 0.0, 0.0)):
    wall_mat = next(m for m in materials if m.name == wall.material)
    e_star = effective_modulus(E, NU, wall_mat.youngs_modulus_Pa, wall_mat.poisson_ratio)
    m = 4.0 / 3.0 * math.pi * R**3 * RHO
    tc = hertz_theory(e_star, R, m, v)["tc"]
    n = np.asarray(wall.normal)
    start = np.asarray(wall.point_m) + n * (R + 0.05 * v * tc)
    return Scenario(
        name="wall_impact", spheres=(sphere(1, tuple(start), tuple(-v * n)),),
        materials=materials, walls=(wall,), gravity_m_s2=gravity,
        contact=ContactLaw(restitution=restitution, damping_law=law,
                           tension_at_separation=tension),
        dt_s=tc / steps_per_tc, duration_s=1.4 * tc, output_every=1)


def run(engine: LammpsEngine, scenario: Scenario, tmp_path: Path, label: str):
    t0 = time.perf_counter()
    record = engine.run(engine.render(scenario), tmp_path / label)
    traj = engine.read(record.workdir)
    TIMINGS[label] = time.perf_counter() - t0
    return traj


def contact_phase(t, overlap):
    """Interpolated start and end of the first contact, max overlap (physics.md section 1)."""
    inside = overlap > 0
    k0 = int(np.argmax(inside))
    k1 = k0 + int(np.argmax(~inside[k0:]))
    t_start = t[k0 - 1] + (t[k0] - t[k0 - 1]) * (-overlap[k0 - 1]) / (overlap[k0] - overlap[k0 - 1])
    t_end = t[k1 - 1] + (t[k1] - t[k1 - 1]) * overlap[k1 - 1] / (overlap[k1 - 1] - overlap[k1])
    return t_start, t_end, k0, k1


def normal_speeds(t, vn, t_start, t_end):
    return np.interp(t_start, t, vn), np.interp(t_end, t, vn)


# --- pure: the mapping ----------------------------------------------------------------------

def test_partner_material_reproduces_true_effective_moduli_of_a_dissimilar_pair():
    e_x, nu_x = partner_material(7.0e10, 0.22, 2.1e11, 0.3)
    e_star, g_star = lammps_moduli(e_x, nu_x)
    assert e_star == pytest.approx(effective_modulus(7.0e10, 0.22, 2.1e11, 0.3), rel=1e-14)
    assert g_star == pytest.approx(effective_shear_modulus(7.0e10, 0.22, 2.1e11, 0.3), rel=1e-14)
    assert 0.22 <= nu_x <= 0.3


def test_partner_of_a_rigid_wall_is_twice_the_modulus_and_the_same_poisson_ratio():
    assert partner_material(E, NU, math.inf, 0.4) == (2.0 * E, NU)
    e_star, g_star = lammps_moduli(2.0 * E, NU)
    assert e_star == pytest.approx(E / (1 - NU**2), rel=1e-15)
    assert g_star == pytest.approx(E / (2 * (1 + NU)) / (2 - NU), rel=1e-15)


def test_load_expression_is_the_piecewise_linear_magnitude_with_the_last_ramp_extended():
    times, forces = (0.0, 0.1, 0.3), (0.0, 2.0, 2.0)
    expr = load_expression(times, forces)
    load = Load(1, (1, 0, 0), times, forces)
    for t in (0.0, 0.05, 0.1, 0.2, 0.3, 0.5):
        value = eval(expr.replace("time", repr(t)))  # noqa: S307 - the adapter's own formula
        assert value == pytest.approx(load.magnitude_N(t), abs=1e-12)
    assert load_expression((0.0,), (3.5,)) == "(3.5)"


def test_native_parameters_name_what_lammps_is_given(engine):
    sc = wall_impact(restitution=0.35, law="standard")
    p = engine.native_parameters(sc)
    assert p["coeff_restitution"] == pytest.approx(0.35, rel=1e-12)
    assert p["limit_damping"] == "yes"
    assert p["wall1_type1_E"] == 2.0 * E and p["wall1_type1_nu"] == NU
    assert p["wall1_type1_E_eff"] == pytest.approx(E / (1 - NU**2), rel=1e-14)
    g_star = E / (2 * (1 + NU)) / (2 - NU)
    assert p["wall1_type1_x_gamma_t"] == pytest.approx(2 * math.sqrt(g_star * (1 - NU**2) / E))
    assert p["dt"] == sc.dt_s


def test_clamp_corrected_restitution_is_given_to_lammps_as_the_standard_e_of_the_same_zeta(engine):
    p = engine.native_parameters(wall_impact(restitution=0.5))
    zeta = damping.zeta_clamp_corrected(0.5)
    assert p["damping_ratio"] == zeta
    assert p["coeff_restitution"] == pytest.approx(damping.restitution_standard(zeta), rel=1e-14)
    assert p["coeff_restitution"] < 0.5


def test_overdamped_restitution_is_unsupported_with_the_reason(engine):
    support = engine.supports(wall_impact(restitution=0.1))  # clamped e = 0.1 needs zeta > 1
    assert not support and "overdamped" in support.reason
    with pytest.raises(InputError):
        engine.render(wall_impact(restitution=0.1))


def test_capillary_bridges_are_unsupported(engine):
    sc = wall_impact()
    sc = Scenario(**{**sc.__dict__, "capillary": Capillary(1e-9, 0.072)})
    assert not engine.supports(sc)


# --- golden inputs --------------------------------------------------------------------------

def golden_scenarios():
    steel = Material("steel", 2.1e11, 0.3)
    tilted = Wall(-2, (0.0, 0.0, -0.001), (0.0, math.sin(0.3), math.cos(0.3)), "steel")
    mixed = Scenario(
        name="mixed", materials=(GLASS, steel, RIGID),
        spheres=(sphere(1, (0.0, 0.0, 0.01), (0.1, 0.0, -0.5), omega=(0.0, 1.0, 0.0)),
                 sphere(2, (0.0095, 0.0, 0.01), material="steel", radius=0.005),
                 sphere(3, (0.02, 0.0, 0.01), fixed=True)),
        walls=(FLOOR, tilted), gravity_m_s2=(0.0, 0.0, -9.81),
        contact=ContactLaw(restitution=0.6, friction=0.4, rolling_friction=0.05),
        dt_s=1e-7, duration_s=1e-4, output_every=50, max_overlap_m=1e-5)
    hooke = Scenario(
        name="hooke", materials=(GLASS, RIGID), spheres=(sphere(1, (0.0, 0.0, 0.005), (0, 0, -1)),),
        walls=(FLOOR,), contact=ContactLaw(normal_model="hooke", normal_stiffness_N_m=1e5,
                                           restitution=0.5, tension_at_separation=True,
                                           damping_law="standard", tangential_damping=False),
        dt_s=1e-6, duration_s=1e-3, output_every=10)
    return {"wall_impact": wall_impact(), "mixed_materials_tilted_wall": mixed,
            "hooke_tension": hooke, "cantilever": chain(6, "cantilever", tip_load=0.5)}


@pytest.mark.parametrize("name", ["cantilever", "hooke_tension", "mixed_materials_tilted_wall",
                                  "wall_impact"])
def test_rendered_input_matches_the_golden_file(engine, name):
    bundle = engine.render(golden_scenarios()[name])
    for fname in ("in.lammps", "spheres.data"):
        check_golden(bundle.files[fname], GOLDEN / f"{name}.{fname}")


def test_render_is_pure_and_says_units_si(engine, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    bundle = engine.render(wall_impact())
    assert "units si" in bundle.files["in.lammps"].splitlines()
    assert "scenario.json" in bundle.files and list(tmp_path.iterdir()) == []
    assert "damping coeff_restitution" in bundle.files["in.lammps"]


# --- real engine: availability ----------------------------------------------------------------

@pytest.mark.engine
def test_lammps_is_found_from_the_running_interpreter_with_granular_and_bpm(engine):
    av = engine.availability()
    assert av.available, av.reason
    assert "Jul 2025" in av.version
    assert {"GRANULAR", "BPM"} <= set(engine.capabilities())
    assert "LD_LIBRARY_PATH" in engine.environment()


# --- real engine: Hertz impacts ---------------------------------------------------------------

@pytest.mark.engine
def test_hertz_sphere_wall_impact_matches_contact_time_overlap_and_force(engine, tmp_path):
    sc = wall_impact(v=1.0)
    traj = run(engine, sc, tmp_path, "hertz_wall")
    p = traj.sphere(1)
    t, overlap = p["t_s"].to_numpy(), R - p["z_m"].to_numpy()
    t0, t1, _, _ = contact_phase(t, overlap)
    th = hertz_theory(E / (1 - NU**2), R, sc.spheres[0].mass_kg, 1.0)
    assert t1 - t0 == pytest.approx(th["tc"], rel=0.01)
    assert overlap.max() == pytest.approx(th["delta"], rel=0.005)
    assert p["fz_N"].max() == pytest.approx(th["force"], rel=0.005)
    c = traj.contacts
    assert (c["j"] == -1).all() and c["fn_N"].max() == pytest.approx(th["force"], rel=0.005)
    v_in, v_out = normal_speeds(t, p["vz_m_s"].to_numpy(), t0, t1)
    assert -v_out / v_in == pytest.approx(1.0, abs=0.005)


@pytest.mark.engine
def test_hertz_sphere_sphere_impact_matches_contact_time_overlap_and_force(engine, tmp_path):
    v = 0.5  # each sphere; relative speed 1 m/s
    m = 4.0 / 3.0 * math.pi * R**3 * RHO
    th = hertz_theory(E / (2 * (1 - NU**2)), R / 2, m / 2, 2 * v)
    gap = 0.05 * th["tc"] * 2 * v
    sc = Scenario(name="pair", materials=(GLASS,),
                  spheres=(sphere(1, (-R - gap / 2, 0, 0), (v, 0, 0)),
                           sphere(2, (R + gap / 2, 0, 0), (-v, 0, 0))),
                  contact=ContactLaw(restitution=1.0), dt_s=th["tc"] / 200,
                  duration_s=1.4 * th["tc"], output_every=1)
    traj = run(engine, sc, tmp_path, "hertz_pair")
    a, b = traj.sphere(1), traj.sphere(2)
    t = a["t_s"].to_numpy()
    overlap = 2 * R - (b["x_m"] - a["x_m"]).to_numpy()
    t0, t1, _, _ = contact_phase(t, overlap)
    assert t1 - t0 == pytest.approx(th["tc"], rel=0.01)
    assert overlap.max() == pytest.approx(th["delta"], rel=0.005)
    assert (-a["fx_N"]).max() == pytest.approx(th["force"], rel=0.005)
    pairs = traj.contacts
    assert set(zip(pairs["i"], pairs["j"], strict=True)) == {(1, 2)}
    assert pairs["fn_N"].max() == pytest.approx(th["force"], rel=0.005)
    assert pairs["overlap_m"].max() == pytest.approx(th["delta"], rel=0.005)


@pytest.mark.engine
def test_tilted_wall_through_a_region_plane_gives_the_same_hertz_impact(engine, tmp_path):
    n = (0.0, math.sin(0.4), math.cos(0.4))
    sc = wall_impact(wall=Wall(-1, (0.0, 0.0, 0.0), n, "rigid"))
    assert "wall/gran/region" in engine.render(sc).files["in.lammps"]
    traj = run(engine, sc, tmp_path, "hertz_tilted_wall")
    p = traj.sphere(1)
    x = p[["x_m", "y_m", "z_m"]].to_numpy()
    overlap = R - x @ np.asarray(n)
    t0, t1, _, _ = contact_phase(p["t_s"].to_numpy(), overlap)
    th = hertz_theory(E / (1 - NU**2), R, sc.spheres[0].mass_kg, 1.0)
    assert t1 - t0 == pytest.approx(th["tc"], rel=0.01)
    assert overlap.max() == pytest.approx(th["delta"], rel=0.005)


@pytest.mark.engine
def test_finite_wall_material_gives_the_dissimilar_hertz_contact(engine, tmp_path):
    steel = Material("steel", 2.1e11, 0.3)
    sc = wall_impact(wall=Wall(-1, (0, 0, 0), (0, 0, 1), "steel"), materials=(GLASS, steel))
    traj = run(engine, sc, tmp_path, "hertz_steel_wall")
    p = traj.sphere(1)
    t, overlap = p["t_s"].to_numpy(), R - p["z_m"].to_numpy()
    t0, t1, _, _ = contact_phase(t, overlap)
    th = hertz_theory(effective_modulus(E, NU, 2.1e11, 0.3), R, sc.spheres[0].mass_kg, 1.0)
    assert t1 - t0 == pytest.approx(th["tc"], rel=0.01)
    assert p["fz_N"].max() == pytest.approx(th["force"], rel=0.005)


# --- real engine: restitution ---------------------------------------------------------------

@pytest.mark.engine
@pytest.mark.parametrize("e, law, tension", [(0.5, "clamp_corrected", False),
                                             (0.35, "standard", False),
                                             (0.5, "standard", True),
                                             (0.9, "clamp_corrected", False)])
def test_restitution_matches_the_damping_law(engine, tmp_path, e, law, tension):
    sc = wall_impact(restitution=e, law=law, tension=tension)
    traj = run(engine, sc, tmp_path, f"restitution_{e}_{law}_{tension}")
    p = traj.sphere(1)
    t, overlap = p["t_s"].to_numpy(), R - p["z_m"].to_numpy()
    if tension:
        t0, t1, _, _ = contact_phase(t, overlap)
    else:  # a clamped contact ends when the force reaches zero, before the overlap closes
        t0, _, k0, _ = contact_phase(t, overlap)
        fz = p["fz_N"].to_numpy()
        k1 = k0 + 2 + int(np.argmax(fz[k0 + 2:] <= 0.0))
        t1 = t[k1]
    v_in, v_out = normal_speeds(t, p["vz_m_s"].to_numpy(), t0, t1)
    expected = damping.expected_restitution(e, law, tension)
    assert -v_out / v_in == pytest.approx(expected, rel=0.005)
    if not tension:
        assert p["fz_N"].min() >= 0.0  # limit_damping: never attractive


# --- real engine: friction slope --------------------------------------------------------------

def slope(mu, theta_deg, rolling=0.0):
    th = math.radians(theta_deg)
    g = 9.81
    m = 4.0 / 3.0 * math.pi * R**3 * RHO
    e_star = E / (1 - NU**2)
    delta0 = (m * g * math.cos(th) / (4.0 / 3.0 * e_star * math.sqrt(R))) ** (2.0 / 3.0)
    tc = hertz_theory(e_star, R, m, 0.01)["tc"]
    return Scenario(
        name="slope", materials=(GLASS, RIGID), walls=(FLOOR,),
        spheres=(sphere(1, (0.0, 0.0, R - delta0)),),
        gravity_m_s2=(g * math.sin(th), 0.0, -g * math.cos(th)),
        contact=ContactLaw(restitution=0.5, friction=mu, rolling_friction=rolling),
        dt_s=tc / 50, duration_s=0.2, output_every=200, max_overlap_m=delta0)


def fitted_acceleration(traj, t_from=0.05):
    p = traj.sphere(1)
    sel = p["t_s"] >= t_from
    return np.polyfit(p["t_s"][sel], p["vx_m_s"][sel], 1)[0]


@pytest.mark.engine
def test_sphere_on_incline_rolls_at_five_sevenths_g_sin_theta(engine, tmp_path):
    traj = run(engine, slope(0.5, 30.0), tmp_path, "incline_roll")
    expected = 5.0 / 7.0 * 9.81 * math.sin(math.radians(30))
    assert fitted_acceleration(traj) == pytest.approx(expected, rel=0.005)


@pytest.mark.engine
def test_sphere_on_steep_incline_slides_at_g_sin_minus_mu_cos(engine, tmp_path):
    traj = run(engine, slope(0.1, 30.0), tmp_path, "incline_slide")
    th = math.radians(30)
    assert fitted_acceleration(traj) == pytest.approx(9.81 * (math.sin(th) - 0.1 * math.cos(th)),
                                                      rel=0.005)


@pytest.mark.engine
def test_rolling_resistance_reduces_rolling_acceleration(engine, tmp_path):
    traj = run(engine, slope(0.5, 30.0, rolling=0.1), tmp_path, "incline_rolling_resistance")
    th = math.radians(30)
    expected = 5.0 / 7.0 * 9.81 * (math.sin(th) - 0.1 * math.cos(th))
    assert fitted_acceleration(traj) == pytest.approx(expected, rel=0.005)


# --- real engine: forces, fixed spheres, loads, local damping -----------------------------------

@pytest.mark.engine
def test_sphere_resting_on_a_wall_reports_the_contact_force_m_g_not_zero(engine, tmp_path):
    sc = slope(0.5, 0.0)
    sc = Scenario(**{**sc.__dict__, "duration_s": 0.01, "output_every": 100})
    traj = run(engine, sc, tmp_path, "resting")
    p = traj.sphere(1)
    m = sc.spheres[0].mass_kg
    assert p["fz_N"].iloc[0] == pytest.approx(m * 9.81, rel=1e-6)  # step 0 included
    assert p["fz_N"].iloc[-1] == pytest.approx(m * 9.81, rel=1e-3)
    e = traj.energy
    measured = ["kinetic_J", "rotational_J", "potential_J"]
    assert np.isfinite(e[measured].to_numpy()).all()
    # LAMMPS reports no spring or dissipated energy: "not provided", never a residual
    assert e[["elastic_J", "dissipated_J"]].isna().all().all()


@pytest.mark.engine
def test_fixed_sphere_stays_put_and_reports_its_contact_force_under_a_ramped_load(engine,
                                                                                   tmp_path):
    # Sphere 2 is pushed onto the fixed sphere 1 by a load ramping 0 -> 1 N over 1 ms, then held.
    sc = Scenario(name="push", materials=(GLASS,),
                  spheres=(sphere(1, (0.0, 0.0, 0.0), fixed=True), sphere(2, (2 * R, 0.0, 0.0))),
                  loads=(Load(2, (-1.0, 0.0, 0.0), (0.0, 1e-3, 2e-3), (0.0, 1.0, 1.0)),),
                  contact=ContactLaw(restitution=0.5), local_damping=0.7,
                  dt_s=2e-8 * 50, duration_s=0.02, output_every=100)
    traj = run(engine, sc, tmp_path, "fixed_and_load")
    a, b = traj.sphere(1), traj.sphere(2)
    assert (a["x_m"] == 0.0).all() and (a["vx_m_s"] == 0.0).all()
    # at equilibrium the contact force on each sphere balances the 1 N load
    assert a["fx_N"].iloc[-1] == pytest.approx(-1.0, rel=1e-3)
    assert b["fx_N"].iloc[-1] == pytest.approx(1.0, rel=1e-3)
    e_star = E / (2 * (1 - NU**2))
    delta = (1.0 / (4.0 / 3.0 * e_star * math.sqrt(R / 2))) ** (2 / 3)
    assert 2 * R - b["x_m"].iloc[-1] == pytest.approx(delta, rel=1e-3)


@pytest.mark.engine
def test_cundall_local_damping_scales_an_accelerating_force_by_one_minus_alpha(engine, tmp_path):
    sc = Scenario(name="fall", materials=(GLASS,), spheres=(sphere(1, (0.0, 0.0, 0.0)),),
                  gravity_m_s2=(0.0, 0.0, -9.81), local_damping=0.3, contact=ContactLaw(),
                  dt_s=1e-4, duration_s=0.1, output_every=10)
    traj = run(engine, sc, tmp_path, "cundall_fall")
    p = traj.sphere(1)
    sel = p["t_s"] > 0.01
    acc = np.polyfit(p["t_s"][sel], p["vz_m_s"][sel], 1)[0]
    assert acc == pytest.approx(-9.81 * 0.7, rel=1e-6)
    assert (p["fz_N"] == 0.0).all()  # no contact: gravity and damping are not contact forces


# --- real engine: bonds -------------------------------------------------------------------------

BOND = dict(youngs_modulus_Pa=1.0e8, poisson_ratio=0.25, tensile_strength_Pa=1.0e6,
            shear_strength_Pa=1.0e6)


def chain(n, mode, tip_load=1.0, rate=None, strengths=None, radius_ratio=1.0, damping_c=0.7):
    """A straight chain along x of n + 1 spheres (n bonds); root fixed; tip load along x
    (tension) or -z (cantilever) ramped to tip_load, then at ``rate`` N/s."""
    bm = BondMaterial(**{**BOND, **(strengths or {})}, radius_ratio=radius_ratio)
    spheres = tuple(sphere(k + 1, (2 * R * k, 0.0, 0.0), fixed=(k == 0)) for k in range(n + 1))
    bonds = tuple(Bond(k + 1, k + 2) for k in range(n))
    m = spheres[0].mass_kg
    k_ax = bm.youngs_modulus_Pa * math.pi * (radius_ratio * R) ** 2 / (2 * R)
    dt = 0.1 * math.sqrt(m / k_ax)
    t_ramp = 400 * 2 * math.pi * math.sqrt(m / k_ax) * n
    times, forces = [0.0, t_ramp, 2 * t_ramp], [0.0, tip_load, tip_load]
    if rate:
        f_break = BOND["tensile_strength_Pa"] * math.pi * (radius_ratio * R) ** 2
        duration = 2 * t_ramp + 1.2 * (f_break - tip_load) / rate
        times.append(duration)
        forces.append(tip_load + rate * (duration - 2 * t_ramp))
    else:
        duration = 2.5 * t_ramp
    direction = (1.0, 0.0, 0.0) if mode == "tension" else (0.0, 0.0, -1.0)
    return Scenario(name=f"chain_{mode}", materials=(GLASS,), spheres=spheres, bonds=bonds,
                    bond_material=bm, loads=(Load(n + 1, direction, tuple(times),
                                                  tuple(forces)),),
                    contact=ContactLaw(restitution=0.5), local_damping=damping_c,
                    dt_s=dt, duration_s=duration, output_every=50)


@pytest.mark.engine
def test_chain_in_tension_breaks_at_sigma_c_times_area(engine, tmp_path):
    sc = chain(5, "tension", tip_load=5.0, rate=2000.0)
    traj = run(engine, sc, tmp_path, "chain_tension")
    bonds = traj.bonds
    broken = bonds[~bonds["intact"]]
    assert not broken.empty
    t_break = broken["t_s"].min()
    load = sc.loads[0]
    area = math.pi * R**2
    # the first output at which a bond is broken: the load then (within one output interval)
    print(f"chain first break at load {load.magnitude_N(t_break)!r} N, "
          f"sigma_c A = {BOND['tensile_strength_Pa'] * area!r} N")
    assert load.magnitude_N(t_break) == pytest.approx(BOND["tensile_strength_Pa"] * area, rel=0.02)
    before = traj.particles[np.isclose(traj.particles["t_s"], t_break - sc.dt_s * 50)]
    root = before[before["id"] == 1]
    assert root["fx_N"].iloc[0] == pytest.approx(BOND["tensile_strength_Pa"] * area, rel=0.02)


@pytest.mark.engine
def test_cantilever_tip_deflection_matches_the_exact_discrete_chain_formula(engine, tmp_path):
    n, p_tip = 8, 0.02
    sc = chain(n, "cantilever", tip_load=p_tip, strengths={"tensile_strength_Pa": math.inf,
                                                            "shear_strength_Pa": math.inf})
    traj = run(engine, sc, tmp_path, "cantilever")
    tip = traj.sphere(n + 1)
    deflection = -tip["z_m"].iloc[-1]
    bm = sc.bond_material
    lb, rb = 2 * R, R
    area, inertia = math.pi * rb**2, math.pi * rb**4 / 4
    exact = (p_tip * (n * lb) ** 3 / (3 * bm.youngs_modulus_Pa * inertia) * (1 - 1 / (4 * n * n))
             + n * p_tip / (bm.shear_modulus_Pa * area / lb))
    print(f"cantilever tip deflection {deflection!r} m, exact discrete {exact!r} m, "
          f"error {deflection / exact - 1:+.3%}")
    assert deflection == pytest.approx(exact, rel=0.01)
    assert traj.bonds["intact"].all()


# --- real engine: sanity --------------------------------------------------------------------

@pytest.mark.engine
def test_a_time_step_far_above_critical_is_reported_unstable(engine, tmp_path):
    sc = wall_impact(steps_per_tc=200)
    sc = Scenario(**{**sc.__dict__, "dt_s": sc.dt_s * 400, "duration_s": sc.dt_s * 4000,
                     "force_dt": True, "gravity_m_s2": (0.0, 0.0, -9.81)})
    with pytest.raises(UnstableRun) as info:
        run(engine, sc, tmp_path, "unstable")
    assert info.value.status == "unstable"


@pytest.mark.engine
@pytest.mark.parametrize("name", ["hooke_tension", "mixed_materials_tilted_wall"])
def test_golden_inputs_run_and_read_back(engine, tmp_path, name):
    traj = run(engine, golden_scenarios()[name], tmp_path, f"golden_{name}")
    assert not traj.particles.empty and np.isfinite(
        traj.energy[["kinetic_J", "rotational_J", "potential_J"]]).all().all()


def test_report_run_times():
    """Not a check: prints the wall time of each real-engine run (pytest -s shows it)."""
    for label, seconds in sorted(TIMINGS.items()):
        print(f"lammps run {label}: {seconds:.2f} s")
