"""LAMMPS adapter: what is specific to this engine.

Pure tests: the material mapping (the partner material that reproduces a dissimilar pair's E*
and G*), the load expression, native parameters and support decisions (overdamped restitution,
capillary bridges, the BPM package for bonds), plan/render purity and the golden inputs.
Real-engine tests: what the conformance suite (tests/test_conformance.py) does not check — the
installed build (GRANULAR and BPM), the contacts table of an impact and its force vectors
(they sum to each sphere's contact force: a poured bed, oblique impacts), a tilted wall (a
``wall/gran/region`` plane), a finite wall material, the clamped restitution 0.4333 of
docs/engines.md#clamped-restitution-check with the reported force never attractive
(``limit_damping``), contact-only forces (a resting sphere reports m g), fixed spheres (under a
load that is not in the force, and the clamped root of a bonded chain), Cundall local damping,
the golden inputs run, and the periodic box (the servo's law and timing on a lattice whose
stress is a Hertz force of the box's side, and the periodic_compression acceptance at 32
spheres). Each physics reference is the cases' own (``Case.theory`` and
``Case.tolerance_for``, or workbench/cases/theory.py). The physics of the default suite on
LAMMPS — Hertz impacts, restitution in the three damping arms, the incline and rolling
resistance, the bonded beam in bending and tension, a time step above the critical one — and its
agreement with the other engines live in the conformance suite.

Regenerate the golden inputs with ``WORKBENCH_REGEN_GOLDEN=1``.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from case_runs import (
    CONTACT_FORCE_RUNS,
    assert_contact_forces_complete,
    assert_meets_theory,
    clamped_restitution_check,
    periodic_compression_acceptance,
    run,
    run_case,
)
from golden_compare import check_golden
from periodic_lattice import check_the_servo_law, periodic_lattice

from comparisons.checks import compare
from own_solver.loads import hinge_terms
from own_solver.materials import contact_moduli
from workbench import damping
from workbench.cases import get_case
from workbench.cases import theory as th
from workbench.engines import lammps as lammps_module
from workbench.engines.base import Unsupported
from workbench.engines.lammps import (
    CELL_FILE,
    CONTACTS_FILE,
    LammpsEngine,
    LammpsPlan,
    lammps_moduli,
    load_expression,
    partner_material,
)
from workbench.errors import ParseError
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
from workbench.trajectory import CELL_COLUMNS


def effective_modulus(e1, nu1, e2, nu2):
    return contact_moduli(e1, nu1, e2, nu2)[0]


def effective_shear_modulus(e1, nu1, e2, nu2):
    return contact_moduli(e1, nu1, e2, nu2)[1]


GOLDEN = Path(__file__).parent / "golden" / "lammps"

# Glass-like sphere on a rigid wall, the set-up of docs/engines.md#clamped-restitution-check:
# R = 4 mm, E = 70 GPa.
R, RHO, E, NU = 0.004, 2500.0, 7.0e10, 0.28
GLASS = Material("glass", E, NU)
#: The E* LAMMPS gives a pair of glass spheres (the periodic lattice's Hertz force).
LATTICE_E_STAR = lammps_moduli(E, NU)[0]
RIGID = Material("rigid", math.inf, NU)
FLOOR = Wall(-1, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), "rigid")


@pytest.fixture(scope="module")
def engine() -> LammpsEngine:
    return LammpsEngine()


def sphere(i, pos, vel=(0.0, 0.0, 0.0), fixed=False, radius=R, material="glass", omega=(0, 0, 0)):
    return Sphere(i, pos, radius, RHO, material, velocity_m_s=vel, fixed=fixed,
                  angular_velocity_rad_s=omega)


MASS = sphere(1, (0.0, 0.0, 0.0)).mass_kg
#: The impact of the pure tests and of a golden input: 1 m/s along -z onto the floor from a gap
#: closed in t_c/20, dt = t_c/200 and 1.4 t_c of the elastic Hertz impact (fixed numbers: the
#: golden file holds them).
IMPACT_START_Z, IMPACT_DT_S, IMPACT_DURATION_S = (0.00400103380646518, 1.0338064651804558e-07,
                                                  2.894658102505276e-05)


def wall_impact(restitution=1.0, law="clamp_corrected", tension=False):
    return Scenario(
        name="wall_impact", spheres=(sphere(1, (0.0, 0.0, IMPACT_START_Z), (0.0, 0.0, -1.0)),),
        materials=(GLASS, RIGID), walls=(FLOOR,),
        contact=ContactLaw(restitution=restitution, damping_law=law,
                           tension_at_separation=tension),
        dt_s=IMPACT_DT_S, duration_s=IMPACT_DURATION_S, output_every=1)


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
    expr = load_expression(*hinge_terms(times, forces))
    load = Load(1, (1, 0, 0), times, forces)
    for t in (0.0, 0.05, 0.1, 0.2, 0.3, 0.5):
        value = eval(expr.replace("time", repr(t)))  # noqa: S307 - the adapter's own formula
        assert value == pytest.approx(load.magnitude_N(t), abs=1e-12)
    assert load_expression(*hinge_terms((0.0,), (3.5,))) == "(3.5)"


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
    with pytest.raises(Unsupported, match="overdamped"):
        engine.plan(wall_impact(restitution=0.1))
    with pytest.raises(Unsupported):
        engine.render(wall_impact(restitution=0.1))


def test_capillary_bridges_are_unsupported(engine):
    sc = wall_impact()
    sc = Scenario(**{**sc.__dict__, "capillary": Capillary(1e-9, 0.072)})
    assert not engine.supports(sc)


def test_plan_is_si_numbers_and_its_native_is_what_is_reported(engine):
    sc = golden_scenarios()["cantilever"]
    plan = engine.plan(sc)
    assert isinstance(plan, LammpsPlan)
    assert engine.native_parameters(sc) == dict(plan.native)
    assert plan.native["bond1_k_r"] == plan.bonds[0].coefficients[0]
    assert all(isinstance(c, float) for c in plan.bond_types[1])
    assert engine.render(sc).files == engine.render_plan(plan).files
    with pytest.raises(AttributeError):
        plan.dt_s = 1.0  # frozen


def test_plan_and_render_start_no_process_and_bonds_need_the_bpm_package(monkeypatch):
    def no_process(*args, **kwargs):
        raise AssertionError("plan/render started a process")

    monkeypatch.setattr(lammps_module, "probe", no_process)
    engine = LammpsEngine()
    sc = golden_scenarios()["cantilever"]
    engine.render(sc)
    engine._packages = ("GRANULAR",)  # a build without BPM, as probed once
    monkeypatch.setattr(engine, "availability", lambda: None)
    support = engine.supports(sc)
    assert not support and support.reason == "this LAMMPS build lacks the BPM package (bonds)"
    assert engine.supports(wall_impact())


def test_declared_data(engine):
    assert engine.style == ("tab:green", ":") and engine.mpi
    assert engine.models["bond_failure"].name == "additive"
    assert "f_r/f_rc + |f_s|/f_sc" in engine.models["bond_failure"].description
    assert engine.mpi_launcher(3)[-2:] == ["-n", "3"]
    assert engine.stepping_time(Path("/nonexistent")) == (None, "no 'Loop time' line in "
                                                                "log.lammps")


# --- pure: the periodic cell --------------------------------------------------------------------

def test_a_periodic_cell_is_a_periodic_box_deformed_by_the_servo_and_reported(engine):
    sc = periodic_lattice(GLASS, R, RHO, LATTICE_E_STAR)
    cell = sc.periodic
    assert engine.supports(sc)
    plan = engine.plan(sc)
    assert plan.box == (0.0, cell.lengths_m[0], 0.0, cell.lengths_m[1], 0.0, cell.lengths_m[2])
    native = engine.native_parameters(sc)
    assert native["periodic.boundary"] == "p p p"
    assert [native[f"periodic.lengths_m[{a}]"] for a in "xyz"] == list(cell.lengths_m)
    assert (native["periodic.servo.target_mean_stress_Pa"], native["periodic.servo.gain_1_s"],
            native["periodic.servo.max_strain_rate_1_s"]) == (
        cell.target_mean_stress_Pa, cell.servo_gain_1_s, cell.max_strain_rate_1_s)
    assert "NULL virial" in native["periodic.servo.pressure"]
    lines = engine.render(sc).files["in.lammps"].splitlines()
    assert "boundary p p p" in lines and "comm_modify vel yes" in lines
    assert "compute servo_pressure all pressure NULL virial" in lines
    assert any(x.startswith("fix deform all deform 1 x variable v_dx v_vx y variable") and
               x.endswith("remap x units box") for x in lines)
    # a scenario without a cell keeps its fixed box and no servo
    plain = engine.render(wall_impact()).files["in.lammps"]
    assert "boundary f f f" in plain.splitlines() and "deform" not in plain
    assert not any(k.startswith("periodic.") for k in engine.native_parameters(wall_impact()))


def test_the_cell_table_is_read_from_fix_print_and_its_absence_is_a_parse_error(engine,
                                                                                tmp_path):
    sc = periodic_lattice(GLASS, R, RHO, LATTICE_E_STAR)
    with pytest.raises(ParseError, match=CELL_FILE):
        engine._read_cell(tmp_path, sc, {})
    (tmp_path / CELL_FILE).write_text("# step lx ly lz pxx pyy pzz\n"
                                      "0 0.024 0.024 0.024 1.5 2.5 3.5\n"
                                      "7 0.023 0.0231 0.0232 4 5 6\n")
    cell = engine._read_cell(tmp_path, sc, {})
    assert tuple(cell.columns) == CELL_COLUMNS
    assert cell["t_s"].tolist() == [0.0, 7 * sc.dt_s]
    assert cell.iloc[1][["ly_m", "sxx_Pa", "szz_Pa"]].tolist() == [0.0231, 4.0, 6.0]
    assert engine._read_cell(tmp_path, wall_impact(), {}) is None


def write_pair_dump(workdir, boundary, row):
    """The contacts dump of step 0 with one row (the pair's ids and its six pair/local
    values), as the input's ``dump local`` writes it, in a box whose faces are ``boundary``
    (ff or pp)."""
    (workdir / CONTACTS_FILE).write_text(
        f"ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n1\nITEM: BOX BOUNDS {boundary} "
        f"{boundary} {boundary}\n0 1\n0 1\n0 1\nITEM: ENTRIES c_pair_ids[1] c_pair_ids[2] "
        "c_pair_local[1] c_pair_local[2] c_pair_local[3] c_pair_local[4] c_pair_local[5] "
        f"c_pair_local[6]\n{row}\n")


def test_a_pair_across_a_face_of_the_periodic_box_gets_its_minimum_image_branch(engine,
                                                                                tmp_path):
    # sphere 1 near x = 0 touches sphere 2 near x = L through the face: the force on 1 by 2
    # points to +x (away from 2's image at x - L), not to -x (away from 2 in the box)
    sc = periodic_lattice(GLASS, R, RHO, LATTICE_E_STAR)
    length, delta, f_n = sc.periodic.lengths_m[0], 1e-6, 3.0
    x = {1: R - delta / 2, 2: length - R + delta / 2}
    write_pair_dump(tmp_path, "pp", f"1 2 {2 * R - delta!r} {f_n} 0.0 0.0 0.0 0.0")
    table = [(0, {"id": np.array([1.0, 2.0]), "x": np.array([x[1], x[2]]),
                  "y": np.full(2, R), "z": np.full(2, R)})]
    (tmp_path / CELL_FILE).write_text(f"0 {length!r} {length!r} {length!r} 0 0 0\n")
    cell = engine._read_cell(tmp_path, sc, {})
    row = engine._read_contacts(tmp_path, sc, table, None, cell).iloc[0]
    assert (row["fx_N"], row["fy_N"], row["fz_N"]) == pytest.approx((f_n, 0.0, 0.0), abs=1e-12)
    assert row["overlap_m"] == pytest.approx(delta, rel=1e-9)


# --- golden inputs --------------------------------------------------------------------------

BOND = dict(youngs_modulus_Pa=1.0e8, poisson_ratio=0.25, tensile_strength_Pa=1.0e6,
            shear_strength_Pa=1.0e6)


def cantilever(n, tip_load):
    """A straight chain along x of n + 1 bonded spheres, the root fixed, a tip load along -z
    ramped to tip_load and held."""
    bm = BondMaterial(**BOND)
    spheres = tuple(sphere(k + 1, (2 * R * k, 0.0, 0.0), fixed=(k == 0)) for k in range(n + 1))
    bonds = tuple(Bond(k + 1, k + 2) for k in range(n))
    m = spheres[0].mass_kg
    k_ax = bm.youngs_modulus_Pa * math.pi * R**2 / (2 * R)
    dt = 0.1 * math.sqrt(m / k_ax)
    t_ramp = 400 * 2 * math.pi * math.sqrt(m / k_ax) * n
    return Scenario(name="chain_cantilever", materials=(GLASS,), spheres=spheres, bonds=bonds,
                    bond_material=bm, loads=(Load(n + 1, (0.0, 0.0, -1.0),
                                                  (0.0, t_ramp, 2 * t_ramp),
                                                  (0.0, tip_load, tip_load)),),
                    contact=ContactLaw(restitution=0.5), local_damping=0.7,
                    dt_s=dt, duration_s=2.5 * t_ramp, output_every=50)


@pytest.mark.parametrize("a, b", [(1, 2), (2, 1)])
def test_a_pair_listed_either_way_gives_the_force_on_the_smaller_id(engine, tmp_path, a, b):
    # under MPI a ghost pair comes as (patom1, patom2) = (2, 1): force and p1-p3 are then on
    # sphere 2, and the row must still hold the force on sphere i = 1 by j = 2
    delta, f_n, f_t = 1e-6, 3.0, 0.5
    x = {1: -R + delta / 2, 2: R - delta / 2}
    sc = Scenario("pair", spheres=(sphere(1, (x[1], 0.0, 0.0)), sphere(2, (x[2], 0.0, 0.0))),
                  materials=(GLASS,), contact=ContactLaw(), dt_s=1e-7, duration_s=1e-7)
    tangential_on_a = {1: (0.0, -f_t, 0.0), 2: (0.0, f_t, 0.0)}[a]
    write_pair_dump(tmp_path, "ff",
                    f"{a} {b} {x[2] - x[1]!r} {f_n} {f_t} {' '.join(map(repr, tangential_on_a))}")
    table = [(0, {"id": np.array([1.0, 2.0]), "x": np.array([x[1], x[2]]),
                  "y": np.zeros(2), "z": np.zeros(2)})]
    row = engine._read_contacts(tmp_path, sc, table, None).iloc[0]
    assert (row["i"], row["j"]) == (1, 2)
    assert row["overlap_m"] == pytest.approx(delta, rel=1e-9)
    # sphere 1 (at -x) is pushed to -x; the tangential force on it is minus that on 2
    assert (row["fx_N"], row["fy_N"], row["fz_N"]) == (-f_n, -f_t, 0.0)
    assert (row["fn_N"], row["ft_N"]) == (f_n, f_t)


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
            "hooke_tension": hooke, "cantilever": cantilever(6, tip_load=0.5),
            "periodic_lattice": periodic_lattice(GLASS, R, RHO, LATTICE_E_STAR)}


@pytest.mark.parametrize("name", ["cantilever", "hooke_tension", "mixed_materials_tilted_wall",
                                  "periodic_lattice", "wall_impact"])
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
    assert "LD_LIBRARY_PATH" in engine.launch().env
    assert "bond_failure:additive" in engine.capabilities()


# --- real engine: impacts ---------------------------------------------------------------------

@pytest.mark.engine
@pytest.mark.parametrize("geometry, pairs", [("sphere_wall", {(1, -1)}),
                                             ("sphere_sphere", {(1, 2)})])
def test_the_contacts_table_holds_the_impact_contact(engine, tmp_path, geometry, pairs):
    # the suite's elastic_impact runs; the contacts table is LAMMPS's own output (the
    # observables come from the particles table)
    r = run_case(engine, tmp_path, "elastic_impact", {"geometry": geometry}, f"hertz_{geometry}")
    c = r.traj.contacts
    assert set(zip(c["i"], c["j"], strict=True)) == pairs
    refs = r.case.theory(r.params)
    for column, name in (("fn_N", "max_normal_force_N"), ("overlap_m", "max_overlap_m")):
        verdict, why = compare(c[column].max(), refs[name],
                               r.case.tolerance_for(name, r.params))[2:]
        assert verdict == "pass", (column, why)


@pytest.mark.engine
@pytest.mark.parametrize("label", sorted(CONTACT_FORCE_RUNS))
def test_the_contact_force_vectors_sum_to_each_spheres_contact_force(engine, tmp_path, label):
    # pairs from compute pair/local (force n + p1-p3 on patom1), walls from the fixes' contacts
    case_name, overrides = CONTACT_FORCE_RUNS[label]
    assert_contact_forces_complete(run_case(engine, tmp_path, case_name, overrides, label))


def tilted(angle):
    """The scenario turned by ``angle`` about x: the floor's normal becomes (0, sin, cos)."""
    c, s = math.cos(angle), math.sin(angle)

    def turn(v):
        return (v[0], c * v[1] + s * v[2], -s * v[1] + c * v[2])

    def change(sc):
        spheres = tuple(dataclasses.replace(b, position_m=turn(b.position_m),
                                            velocity_m_s=turn(b.velocity_m_s))
                        for b in sc.spheres)
        walls = tuple(dataclasses.replace(w, point_m=turn(w.point_m), normal=turn(w.normal))
                      for w in sc.walls)
        return dataclasses.replace(sc, spheres=spheres, walls=walls,
                                   gravity_m_s2=turn(sc.gravity_m_s2))

    return change


@pytest.mark.engine
def test_tilted_wall_through_a_region_plane_gives_the_same_hertz_impact(engine, tmp_path):
    r = run_case(engine, tmp_path, "elastic_impact", {"geometry": "sphere_wall"},
                 "hertz_tilted_wall", change=tilted(0.4))
    assert r.scenario.walls[0].normal == pytest.approx((0.0, math.sin(0.4), math.cos(0.4)))
    assert "wall/gran/region" in engine.render(r.scenario).files["in.lammps"]
    assert_meets_theory(r)


@pytest.mark.engine
def test_finite_wall_material_gives_the_dissimilar_hertz_contact(engine, tmp_path):
    steel = {"wall_youngs_modulus_Pa": 2.1e11, "wall_poisson_ratio": 0.3}
    r = run_case(engine, tmp_path, "elastic_impact", {"geometry": "sphere_wall", **steel},
                 "hertz_steel_wall")
    assert_meets_theory(r)


# --- real engine: restitution ---------------------------------------------------------------

@pytest.mark.engine
def test_limit_damping_clamps_the_force_and_gives_the_measured_restitution_of_engines_md(
        engine, tmp_path):
    # docs/engines.md#lammps-clamping: measured 0.4333 clamped, against the theory's 0.4342
    r = run_case(engine, tmp_path, "restitution_drop", clamped_restitution_check(RHO),
                 "clamped_restitution")
    assert r.observed["restitution_measured"] == pytest.approx(0.4333, abs=1e-3)
    assert_meets_theory(r)
    assert r.traj.sphere(1)["fz_N"].min() >= 0.0  # limit_damping: never attractive


# --- real engine: forces, fixed spheres, loads, local damping -----------------------------------

@pytest.mark.engine
def test_sphere_resting_on_a_wall_reports_the_contact_force_m_g_not_zero(engine, tmp_path):
    g = 9.81
    delta0 = th.hertz_static_overlap(MASS * g, th.contact_moduli(E, NU, math.inf, NU)[0], R)
    sc = Scenario(name="resting", materials=(GLASS, RIGID), walls=(FLOOR,),
                  spheres=(sphere(1, (0.0, 0.0, R - delta0)),), gravity_m_s2=(0.0, 0.0, -g),
                  contact=ContactLaw(restitution=0.5, friction=0.5), dt_s=1e-6,
                  duration_s=0.01, output_every=100, max_overlap_m=delta0)
    traj = run(engine, sc, tmp_path, "resting")
    p = traj.sphere(1)
    assert p["fz_N"].iloc[0] == pytest.approx(MASS * g, rel=1e-6)  # step 0 included
    assert p["fz_N"].iloc[-1] == pytest.approx(MASS * g, rel=1e-3)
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
    delta = th.hertz_static_overlap(1.0, th.contact_moduli(E, NU, E, NU)[0], R / 2)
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


@pytest.mark.engine
def test_the_clamped_root_of_a_bonded_chain_reports_the_bond_force_it_holds(engine, tmp_path):
    # the suite's bonded_beam_break load_mode=tension (its break load: the conformance suite);
    # at the end of the hold the chain is at rest, so the root carries the whole tip load
    r = run_case(engine, tmp_path, "bonded_beam_break", {"load_mode": "tension"},
                 "chain_tension")
    program = r.case.load_program(r.params)
    root = r.traj.sphere(1)
    assert (root["x_m"] == 0.0).all() and (root["vx_m_s"] == 0.0).all()
    held = root[root["t_s"] <= program["hold_end_s"] * (1.0 + 1e-12)]
    assert held["fx_N"].iloc[-1] == pytest.approx(program["hold_N"], rel=1e-6)
    assert not r.traj.bonds["intact"].all()  # and the chain broke later


# --- real engine: golden inputs -----------------------------------------------------------------

@pytest.mark.engine
@pytest.mark.parametrize("name", ["hooke_tension", "mixed_materials_tilted_wall"])
def test_golden_inputs_run_and_read_back(engine, tmp_path, name):
    traj = run(engine, golden_scenarios()[name], tmp_path, f"golden_{name}")
    assert not traj.particles.empty and np.isfinite(
        traj.energy[["kinetic_J", "rotational_J", "potential_J"]]).all().all()


@pytest.mark.engine
def test_a_fixed_sphere_is_an_infinitely_heavy_partner_under_fix_freeze(engine, tmp_path):
    """A damped impact onto a fixed identical sphere: with m* = m (LAMMPS's meff of a frozen
    partner) the clamp-corrected dashpot rebounds with exactly the requested e; with the
    two-body m/2 it would damp 1/√2 as much and rebound higher. The fixed sphere still reports
    its contact force (stored before the freeze zeroes it)."""
    case = get_case("elastic_impact")
    e, v = 0.5, 1.0
    elastic = th.hertz_impact(effective_modulus(E, NU, E, NU), R / 2, MASS, v)
    gap = v * elastic.contact_time_s / 20
    sc = Scenario(name="fixed_partner", materials=(GLASS,),
                  spheres=(sphere(1, (0.0, 0.0, 0.0), fixed=True),
                           sphere(2, (2 * R + gap, 0.0, 0.0), (-v, 0.0, 0.0))),
                  contact=ContactLaw(restitution=e), dt_s=elastic.contact_time_s / 200,
                  duration_s=1.6 * elastic.contact_time_s + gap / v)
    assert "fix freeze fixed freeze" in engine.render(sc).files["in.lammps"]
    traj = run(engine, sc, tmp_path, "fixed_partner_damped")
    params = case.resolve({})
    observed = case.observe(traj, sc, params)
    # the tolerance the workbench measures a restitution to (restitution_drop's)
    tolerance = get_case("restitution_drop").tolerances["restitution_measured"].value
    assert observed["rebound_ratio"] == pytest.approx(e, rel=tolerance)
    fixed, moving = traj.sphere(1), traj.sphere(2)
    assert (fixed["x_m"] == 0.0).all()
    np.testing.assert_allclose(fixed["fx_N"], -moving["fx_N"], rtol=0.0,
                               atol=1e-9 * elastic.max_normal_force_N)


# --- real engine: the periodic cell -----------------------------------------------------------

@pytest.mark.engine
def test_the_servo_deforms_the_box_by_the_law_from_the_pressure_of_the_steps_forces(engine,
                                                                                   tmp_path):
    """The periodic lattice, output every step: a cell-table row holds the box after that
    step's deformation and the pressure of that step's forces, which were computed in the box
    of the row before. So the pressure is the lattice's Hertz stress of the previous row's box,
    and each length grew by clip(g (p − p*)/p*, ±ε̇_max) dt of the row's own pressure, through
    the clipped start and the proportional approach (own_solver.periodic.servo_strain_rate,
    the law's one home). At t = 0 (nothing deformed yet) the Love–Weber stress of the contacts
    table, every pair across a face in it with its image's branch, is the box's stress."""
    sc = periodic_lattice(GLASS, R, RHO, LATTICE_E_STAR)
    check_the_servo_law(run(engine, sc, tmp_path, "periodic_lattice"), sc, LATTICE_E_STAR)


@pytest.mark.engine
def test_periodic_compression_reaches_the_target_and_love_weber_equals_the_box_stress(
        engine, tmp_path):
    """The case's acceptance on LAMMPS at 32 spheres (own's set-up in
    tests/cases/test_periodic_compression.py): the servo holds the box within 1 % of the target
    by both stresses, the Love–Weber stress of the contacts table equals LAMMPS's box stress
    within 0.1 % (measured 1e-7: the forces of the contacts table are recomputed at the output
    step), and every theory check passes."""
    periodic_compression_acceptance(engine, tmp_path)
