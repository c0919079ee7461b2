"""LIGGGHTS-PUBLIC 3.8 adapter: what is specific to this engine.

Pure tests: the plan (support decisions, native parameters: the wall type of a rigid or finite
wall, the damping handed over per law, Hooke's per-type-pair damping, the periodic box),
rendering and its golden inputs, version detection, error markers, parsing (the cell table, a
pair across a face of the periodic box). Real-engine tests: what the conformance suite
(tests/test_conformance.py) does not check — the wall type LIGGGHTS mixes for a finite wall, the
closer tolerances docs/engines.md quotes for an elastic impact on a rigid wall (t_c within 1e-4,
rebound 1.0000), equal and opposite pair forces, the contacts table's force vectors (they sum
to each sphere's contact force: a poured bed, oblique impacts), the Hooke damping law at zero
gravity (down to an overdamped clamped contact, which LIGGGHTS can express), the clamped
restitution 0.4333 of
docs/engines.md#clamped-restitution-check, contact-only forces (a resting sphere reports m g, a
load is not in the force), fixed spheres, the output's step 0 and last step, the error paths,
and the periodic box (the servo's law and timing on a lattice whose stress is a Hertz force of
the box's side, and the periodic_compression acceptance at 32 spheres).
Each physics reference is the cases' own (``Case.theory`` and ``Case.tolerance_for``, or
workbench/cases/theory.py). The physics of the default suite on this engine — Hertz impacts,
restitution in the three damping arms, the incline, a time step above the critical one — and its
agreement with the other engines live in the conformance suite.

Real-engine tests are marked ``engine``; LIGGGHTS is installed here, so they must run, not skip.
Regenerate the golden inputs with ``WORKBENCH_REGEN_GOLDEN=1``.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import jinja2
import numpy as np
import pandas as pd
import pytest
from case_runs import (
    CONTACT_FORCE_RUNS,
    assert_contact_forces_complete,
    assert_meets_theory,
    assert_within,
    clamped_restitution_check,
    periodic_compression_acceptance,
    run,
    run_case,
)
from golden_compare import check_golden
from periodic_lattice import check_the_servo_law, periodic_lattice

from comparisons.checks import Reference, Tolerance
from workbench import damping
from workbench.cases import get_case
from workbench.cases import theory as th
from workbench.engines import get_engine
from workbench.engines.base import Unsupported
from workbench.engines.cell_table import read_cell_table
from workbench.engines.liggghts import (
    CELL_FILE,
    CONTACTS_FILE,
    DUMP_FILE,
    FINAL_DUMP_FILE,
    LOG_FILE,
    RIGID_WALL_FACTOR,
    LiggghtsEngine,
    LiggghtsPlan,
    _environment,
    num,
    pair_contacts,
    parse_dump,
)
from workbench.engines.process import STDOUT_FILE, RunRecord
from workbench.engines.sanity import check_trajectory
from workbench.errors import EngineRunError, ParseError, UnstableRun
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

GOLDEN = Path(__file__).parent / "golden" / "liggghts"

E, NU, R, RHO = 7.0e10, 0.28, 0.004, 2700.0
#: The periodic lattice's one material, and the E* LIGGGHTS mixes for two spheres of it.
LATTICE_MATERIAL = Material("sphere", E, NU)
LATTICE_E_STAR = th.contact_moduli(E, NU, E, NU)[0]
MASS = 4.0 / 3.0 * math.pi * R**3 * RHO
#: The impact of the pure tests and of a golden input: 1 m/s along -z onto the plane z = 0 from
#: a gap of R/1000, dt = t_c/200 and 1.6 t_c + gap/v of the elastic Hertz impact on a rigid wall
#: (fixed numbers: the golden file holds them).
GAP, DT_S, DURATION_S = 1e-3 * R, 1.066126518546366e-07, 3.8116048593483714e-05


# --- scenario builders -----------------------------------------------------------------------
def materials(wall_E=math.inf, wall_nu=NU, sphere_E=E):
    return (Material("sphere", sphere_E, NU), Material("wall", wall_E, wall_nu))


def wall_impact(contact=None, *, wall_E=math.inf, output_every=1):
    return Scenario("wall_impact",
                    spheres=(Sphere(1, (0.0, 0.0, R + GAP), R, RHO, "sphere",
                                    velocity_m_s=(0.0, 0.0, -1.0)),),
                    materials=materials(wall_E), contact=contact or ContactLaw(), dt_s=DT_S,
                    duration_s=DURATION_S, output_every=output_every,
                    walls=(Wall(-1, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), "wall"),))


def pair():
    return Scenario("pair", spheres=(Sphere(1, (-R - GAP, 0.0, 0.0), R, RHO, "sphere",
                                            velocity_m_s=(0.5, 0.0, 0.0)),
                                     Sphere(2, (R + GAP, 0.0, 0.0), R, RHO, "sphere",
                                            velocity_m_s=(-0.5, 0.0, 0.0))),
                    materials=materials(), contact=ContactLaw(), dt_s=DT_S,
                    duration_s=DURATION_S)


@pytest.fixture(scope="module")
def engine():
    return LiggghtsEngine()


@pytest.fixture(scope="module")
def real_engine():
    eng = get_engine("liggghts")
    assert eng.available(), eng.availability().reason
    return eng


# ============================================================================================
# pure tests: no process
# ============================================================================================
def test_registry_finds_the_adapter_and_its_capabilities():
    eng = get_engine("liggghts")
    assert isinstance(eng, LiggghtsEngine)
    caps = eng.capabilities()
    for cap in ("hertz", "hooke", "tangential-history", "rolling-epsd2", "walls-primitive",
                "no-bonds"):
        assert cap in caps
    # declared data: the report's line, MPI, no bond model (LIGGGHTS-PUBLIC runs no bonds)
    assert eng.style == ("tab:blue", "--")
    assert eng.mpi and eng.mpi_launcher(2)[-2:] == ["-np", "2"]
    assert eng.models == {}


def test_the_plan_holds_numbers_and_is_what_is_reported_and_rendered(engine):
    sc = GOLDEN_CASES["hooke_loads_gravity_fixed"]()
    p = engine.plan(sc)
    assert isinstance(p, LiggghtsPlan) and p.scenario == sc
    assert engine.native_parameters(sc) == dict(p.native)
    assert engine.render_plan(p).files == engine.render(sc).files
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.kn = 1.0

    def numbers_only(value):  # SI numbers, words and flags; never formatted numbers
        if isinstance(value, str):
            assert not re.fullmatch(r"[-+.0-9eE]+", value), value
        elif dataclasses.is_dataclass(value) and not isinstance(value, type):
            for f in dataclasses.fields(value):
                if f.name != "scenario":
                    numbers_only(getattr(value, f.name))
        elif isinstance(value, tuple | list):
            for v in value:
                numbers_only(v)
        elif isinstance(value, dict):
            for v in value.values():
                numbers_only(v)
        else:
            assert value is None or isinstance(value, bool | int | float), value

    numbers_only(p)
    assert p.loads[0].first_N == 0.0 and p.loads[0].hinges == ((5000.0, 0.0), (-5000.0, 1e-4))
    assert p.atoms[0].velocity_m_s == (0.0, 0.0, 0.0)  # fixed sphere: at rest
    assert p.gravity == (9.81, (0.0, 0.0, -1.0))


def test_the_plan_refuses_what_liggghts_cannot_run(engine):
    sc = wall_impact()
    with pytest.raises(Unsupported, match="no breakable bond model"):
        engine.plan(dataclasses.replace(sc, spheres=sc.spheres + (
            Sphere(2, (0.0, 0.0, 3 * R), R, RHO, "sphere"),), bonds=(Bond(1, 2),),
            bond_material=BondMaterial(1e9, 0.3, 1e6, 1e6)))
    too_long = dataclasses.replace(sc, duration_s=sc.dt_s * 2.0**31, force_dt=True)
    support = engine.supports(too_long)  # base's supports: the plan, then the step limit
    assert not support and "at most 2147483647 steps" in support.reason


def test_stepping_time_is_the_log_loop_time_minus_output(engine, tmp_path):
    assert engine.stepping_time(tmp_path)[0] is None
    (tmp_path / LOG_FILE).write_text(
        "Loop time of 2.5 on 1 procs for 100 steps with 1 atoms\n"
        "Outpt time (%) = 0.5 (20)\n")
    seconds, how = engine.stepping_time(tmp_path)
    assert seconds == pytest.approx(2.0) and LOG_FILE in how


def test_numbers_are_written_in_exact_shortest_form_and_strings_are_refused():
    assert num(0.1) == "0.1"
    assert float(num(1 / 3)) == 1 / 3
    assert num(7) == "7"
    for bad in ("1.0", True, None):
        with pytest.raises(TypeError):
            num(bad)
    with pytest.raises(ValueError):
        num(math.inf)


def test_templates_are_strict_about_undefined_values():
    with pytest.raises(jinja2.UndefinedError):
        _environment().get_template("in.liggghts.j2").render({})


def test_render_is_pure_and_carries_the_scenario(engine, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    sc = wall_impact()
    bundle = engine.render(sc)
    assert list(tmp_path.iterdir()) == []
    assert set(bundle.files) == {"in.liggghts", "spheres.data", "scenario.json"}
    assert Scenario.from_json(bundle.files["scenario.json"]) == sc
    text = bundle.files["in.liggghts"]
    assert text.count("units           si") == 1
    assert text.index("hard_particles  yes") > text.index("units           si")
    # contact force stored after the walls and before gravity, loads and freeze
    assert text.index("wall/gran") < text.index("store/force")


GOLDEN_CASES = {
    "hertz_rigid_wall_clamped": lambda: wall_impact(ContactLaw(restitution=0.5)),
    "hooke_loads_gravity_fixed": lambda: Scenario(
        "hooke_loads", spheres=(
            Sphere(1, (0.0, 0.0, 0.005), 0.005, 2500.0, "sphere", fixed=True),
            Sphere(2, (0.0, 0.0, 0.0149), 0.005, 2500.0, "sphere",
                   velocity_m_s=(0.1, 0.0, 0.0), angular_velocity_rad_s=(0.0, 2.0, 0.0))),
        materials=materials(), contact=ContactLaw(
            normal_model="hooke", normal_stiffness_N_m=1e5, restitution=0.5, friction=0.3,
            tension_at_separation=True, damping_law="standard", tangential_damping=False),
        dt_s=1e-6, duration_s=1.05e-3, output_every=100,
        walls=(Wall(-1, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), "wall"),),
        gravity_m_s2=(0.0, 0.0, -9.81),
        loads=(Load(2, (1.0, 0.0, 0.0), (0.0, 1e-4, 5e-4), (0.0, 0.5, 0.5)),)),
    "hertz_rolling_finite_walls": lambda: Scenario(
        "box", spheres=(Sphere(1, (0.01, 0.01, 0.01), 0.004, 2500.0, "sphere"),),
        materials=(Material("sphere", 1e8, 0.3), Material("steel", 2.1e11, 0.3)),
        contact=ContactLaw(restitution=0.8, friction=0.5, rolling_friction=0.1),
        dt_s=1e-6, duration_s=1e-4, output_every=10,
        walls=(Wall(-1, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), "steel"),
               Wall(-2, (0.02, 0.0, 0.0), (-1.0, 0.0, 0.0), "steel"),
               Wall(-3, (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), "steel")),
        gravity_m_s2=(0.0, 0.0, -9.81)),
    "periodic_lattice": lambda: periodic_lattice(LATTICE_MATERIAL, R, RHO, LATTICE_E_STAR),
}


@pytest.mark.parametrize("case", sorted(GOLDEN_CASES))
def test_rendered_inputs_match_the_golden_files(engine, case):
    bundle = engine.render(GOLDEN_CASES[case]())
    folder = GOLDEN / case
    for name in ("in.liggghts", "spheres.data"):
        check_golden(bundle.files[name], folder / name)


def test_a_load_is_the_scenario_magnitude_at_every_time(engine):
    load = Load(1, (0.0, 0.0, 1.0), (1e-3, 2e-3, 5e-3), (0.5, 2.0, 1.0))
    sc = Scenario("load", spheres=(Sphere(1, (0.0, 0.0, 0.0), R, RHO, "sphere"),),
                  materials=materials(), contact=ContactLaw(), dt_s=1e-6, duration_s=1e-5,
                  loads=(load,))
    text = engine.render(sc).files["in.liggghts"]
    [expr] = re.findall(r"^variable +load1_N equal (.+)$", text, re.MULTILINE)
    for t in np.linspace(0.0, 8e-3, 81):
        value = eval(expr.replace("v_t", repr(float(t))))  # our own formula, numbers only
        assert value == pytest.approx(load.magnitude_N(float(t)), rel=1e-12, abs=1e-12)


def test_rigid_wall_gets_a_wall_type_whose_mixing_is_exactly_rigid(engine):
    sc = wall_impact()
    npar = engine.native_parameters(sc)
    assert npar["youngsModulus_wall"] == RIGID_WALL_FACTOR * E
    assert npar["Yeff_sphere_wall"] == E / (1 - NU**2)
    g = E / (2 * (1 + NU))
    assert npar["Geff_sphere_wall"] == pytest.approx(g / (2 - NU), rel=1e-15)
    assert npar["coefficientRestitution"] == 1.0 and npar["betaeff"] == 0.0
    assert npar["limitForce"] == "on"


def test_finite_wall_material_is_given_as_is_and_mixed_by_liggghts(engine):
    sc = wall_impact(wall_E=2.1e11)
    e_star = th.contact_moduli(E, NU, 2.1e11, NU)[0]
    npar = engine.native_parameters(sc)
    assert npar["youngsModulus_wall"] == 2.1e11
    assert npar["Yeff_sphere_wall"] == pytest.approx(e_star, rel=1e-15)


def test_hertz_restitution_handed_to_the_engine_follows_the_damping_law(engine):
    std = wall_impact(ContactLaw(restitution=0.35, damping_law="standard"))
    assert engine.native_parameters(std)["coefficientRestitution"] == 0.35
    cc = wall_impact(ContactLaw(restitution=0.5))
    zeta = damping.zeta_clamp_corrected(0.5)
    npar = engine.native_parameters(cc)
    assert npar["coefficientRestitution"] == pytest.approx(damping.restitution_standard(zeta))
    assert npar["damping_ratio_zeta"] == zeta
    e = npar["coefficientRestitution"]
    assert -npar["betaeff"] == pytest.approx(zeta, rel=1e-12)  # beta = ln e / sqrt(...)
    assert "coefficientRestitution peratomtypepair 2 &\n    " + repr(e) in \
        engine.render(cc).files["in.liggghts"]


def test_hooke_damping_is_two_zeta_sqrt_k_over_m_per_type_pair(engine):
    k = 1e5
    law = ContactLaw(normal_model="hooke", normal_stiffness_N_m=k, restitution=0.5)
    sc = wall_impact(law)
    npar = engine.native_parameters(sc)
    zeta = damping.zeta_clamp_corrected(0.5)
    assert npar["kn"] == k and npar["kt"] == k
    assert npar["gamman_sphere_wall"] == pytest.approx(2 * zeta * math.sqrt(k / MASS))
    assert npar["cn_sphere_wall"] == pytest.approx(2 * zeta * math.sqrt(k * MASS))
    assert npar["gamman_sphere_sphere"] == pytest.approx(2 * zeta * math.sqrt(2 * k / MASS))


def test_hooke_can_express_an_overdamped_clamped_contact(engine):
    law = ContactLaw(normal_model="hooke", normal_stiffness_N_m=1e5, restitution=0.1)
    assert engine.supports(wall_impact(law))


@pytest.mark.parametrize("change, words", [
    (dict(bonds=(Bond(1, 2),), bond_material=BondMaterial(1e9, 0.3, 1e6, 1e6)),
     "no breakable bond model"),
    (dict(local_damping=0.7), "local"),
    (dict(capillary=Capillary(1e-12, 0.072)), "Willett"),
    (dict(walls=(Wall(-1, (0.0, 0.0, 0.0), (0.0, 0.6, 0.8), "wall"),)), "not axis-aligned"),
    (dict(walls=(Wall(-1, (0.0, 0.0, 0.0), (0.0, 0.0, -1.0), "wall"),)), "back side"),
    (dict(materials=(Material("sphere", 1e6, 0.3), Material("wall", math.inf, 0.3))),
     "youngsModulus >= 5e+06"),
    (dict(materials=(Material("sphere", E, -0.1), Material("wall", math.inf, 0.3))),
     "poissonsRatio"),
    (dict(contact=ContactLaw(restitution=0.2)), "0.05 < coefficientRestitution"),
    (dict(contact=ContactLaw(restitution=0.04, damping_law="standard")),
     "0.05 < coefficientRestitution"),
])
def test_what_liggghts_cannot_express_is_unsupported_with_the_reason(engine, change, words):
    sc = pair()
    sc = dataclasses.replace(sc, walls=(Wall(-1, (0.0, 0.0, -0.01), (0.0, 0.0, 1.0), "wall"),))
    sc = dataclasses.replace(sc, **change)
    support = engine.supports(sc)
    assert not support
    assert words in support.reason


def test_hooke_with_too_many_mass_classes_is_unsupported(engine):
    spheres = tuple(Sphere(k, (0.01 * k, 0.0, 0.01), 0.001 * (1 + 0.01 * k), RHO, "sphere")
                    for k in range(1, 70))
    law = ContactLaw(normal_model="hooke", normal_stiffness_N_m=1e5, restitution=0.5)
    sc = Scenario("poly", spheres=spheres, materials=materials(), contact=law, dt_s=1e-6,
                  duration_s=1e-4)
    support = engine.supports(sc)
    assert not support and "atom types" in support.reason
    hertz = dataclasses.replace(sc, contact=ContactLaw(restitution=0.5))
    assert engine.supports(hertz)  # Hertz needs one type per material only


# --- pure: the periodic cell ----------------------------------------------------------------
def test_a_periodic_cell_is_a_periodic_box_deformed_by_the_servo_and_reported(engine):
    """docs/engines.md#liggghts-periodic-box: the box is the cell, the servo's pressure, rate
    and deformation are defined in that order (fix ave/time before fix deform: fixes run
    end_of_step in the order defined), the cell table's row at step 0 is printed after a
    ``run 0``; the native parameters; a scenario without a cell keeps its shrink-wrapped box
    (its golden inputs are unchanged) and carries none of it."""
    sc = periodic_lattice(LATTICE_MATERIAL, R, RHO, LATTICE_E_STAR)
    cell = sc.periodic
    assert engine.supports(sc) and "periodic-cell" in engine.capabilities()
    assert engine.plan(sc).box_m == tuple((0.0, length) for length in cell.lengths_m)
    native = engine.native_parameters(sc)
    assert native["periodic.boundary"] == "p p p"
    assert [native[f"periodic.lengths_m[{a}]"] for a in "xyz"] == list(cell.lengths_m)
    assert (native["periodic.servo.target_mean_stress_Pa"], native["periodic.servo.gain_1_s"],
            native["periodic.servo.max_strain_rate_1_s"]) == (
        cell.target_mean_stress_Pa, cell.servo_gain_1_s, cell.max_strain_rate_1_s)
    assert "virial" in native["periodic.servo.pressure"]
    text = engine.render(sc).files["in.liggghts"]
    lines = [" ".join(x.split()) for x in text.splitlines()]
    assert "boundary p p p" in lines and "communicate single vel yes" in lines
    order = ["compute servo_pressure all pressure servo_temp virial",
             "fix servo_pressure all ave/time 1 1 1 c_servo_pressure c_servo_pressure[1] "
             "c_servo_pressure[2] c_servo_pressure[3]",
             "fix deform all deform 1 x variable v_dx v_vx y variable v_dy v_vy z variable "
             "v_dz v_vz remap x units box", "run 0", f"run {sc.n_steps}"]
    assert [lines.index(x) for x in order] == sorted(lines.index(x) for x in order)
    assert lines.index("run 0") < next(k for k, x in enumerate(lines)
                                       if x.startswith("fix cell all print 1 "))
    plain = engine.render(wall_impact()).files["in.liggghts"]
    assert "boundary m m m" in [" ".join(x.split()) for x in plain.splitlines()]
    assert "deform" not in plain and "run 0" not in plain and CELL_FILE not in plain
    assert not any(k.startswith("periodic.") for k in engine.native_parameters(wall_impact()))
    # LIGGGHTS has no local damping: the case with global_damping is unsupported, and says why
    damped = get_case("periodic_compression").build({"n_particles": 40, "global_damping": 0.3})
    support = engine.supports(damped)
    assert not support and "no Cundall local" in support.reason


def test_the_cell_table_is_read_from_its_print_rows_and_its_absence_is_a_parse_error(tmp_path):
    with pytest.raises(ParseError, match=CELL_FILE):
        read_cell_table(tmp_path / CELL_FILE, 1e-6, {})
    (tmp_path / CELL_FILE).write_text("0 0.024 0.024 0.024 1.5 2.5 3.5\n"
                                      "7 0.023 0.0231 0.0232 4 5 6\n")
    cell = read_cell_table(tmp_path / CELL_FILE, 1e-6, {})
    assert tuple(cell.columns) == CELL_COLUMNS
    assert cell["t_s"].tolist() == [0.0, 7e-6]
    assert cell.iloc[1][["ly_m", "sxx_Pa", "szz_Pa"]].tolist() == [0.0231, 4.0, 6.0]
    (tmp_path / CELL_FILE).write_text("0 0.024 0.024\n")
    with pytest.raises(ParseError, match="7 columns"):
        read_cell_table(tmp_path / CELL_FILE, 1e-6, {})


def test_a_pair_across_a_face_of_the_periodic_box_gets_its_minimum_image_branch(engine,
                                                                                tmp_path):
    # sphere 1 near x = 0 touches sphere 2 near x = L through the face: its normal points to
    # +x (away from 2's image at x - L), not to -x (away from 2 in the box), so the force on 1
    # along +x is a repulsive normal force
    sc = periodic_lattice(LATTICE_MATERIAL, R, RHO, LATTICE_E_STAR)
    length, delta, f_n = sc.periodic.lengths_m[0], 1e-6, 3.0
    (tmp_path / CONTACTS_FILE).write_text(
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n1\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n"
        "0 1\nITEM: ENTRIES c_pair_contacts[1] c_pair_contacts[2] c_pair_contacts[4] "
        "c_pair_contacts[5] c_pair_contacts[6] c_pair_contacts[7]\n"
        f"2 1 {-f_n} 0.0 0.0 {delta!r}\n")
    table = pd.DataFrame({"step": [0, 0], "id": [1, 2],
                          "x": [R - delta / 2, length - R + delta / 2], "y": [R, R],
                          "z": [R, R]})
    cell = pd.DataFrame({"t_s": [0.0], "lx_m": [length], "ly_m": [length], "lz_m": [length]})
    row = pair_contacts(tmp_path, table, engine.plan(sc), {}, cell).iloc[0]
    assert (row["i"], row["j"]) == (1, 2)
    assert (row["fx_N"], row["fy_N"], row["fz_N"]) == (f_n, 0.0, 0.0)
    assert row["fn_N"] == pytest.approx(f_n, rel=1e-12) and row["ft_N"] < 1e-12 * f_n
    with pytest.raises(ParseError, match="no row at step 0"):
        pair_contacts(tmp_path, table, engine.plan(sc), {}, cell.assign(t_s=[1.0]))


def test_version_is_parsed_from_the_help_banner(engine, tmp_path):
    fake = tmp_path / "liggghts"
    fake.write_text("#!/bin/sh\necho 'LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, compiled "
                    "2022-01-26 by buildd, git commit unknown)'\n")
    fake.chmod(0o755)
    assert engine._detect_version(str(fake)) == "LIGGGHTS-PUBLIC 3.8.0"
    fake.write_text("#!/bin/sh\necho something else\n")
    with pytest.raises(ValueError):
        engine._detect_version(str(fake))


def _record(tmp_path, stdout, returncode=0):
    tmp_path.mkdir(parents=True, exist_ok=True)
    (tmp_path / STDOUT_FILE).write_text(stdout)
    (tmp_path / DUMP_FILE).write_text("")
    return RunRecord("liggghts", ["liggghts"], returncode, 0.0, 1.0, tmp_path)


def test_error_lines_fail_the_run_even_with_exit_status_zero(engine, tmp_path):
    with pytest.raises(EngineRunError, match="Illegal"):
        engine.check_output(_record(tmp_path / "a", "x\nERROR: Illegal fix command\n"))
    with pytest.raises(EngineRunError, match="ERROR"):  # garbled: junk after the marker line
        engine.check_output(_record(tmp_path / "b", "ERROR: Cannot redefine variable\n\x01\x02"))


def test_lost_atoms_are_an_unstable_run(engine, tmp_path):
    with pytest.raises(UnstableRun):
        engine.check_output(_record(tmp_path, "ERROR: Lost atoms: original 1 current 0\n"))


def test_an_mpi_abort_banner_alone_is_explained(engine, tmp_path):
    banner = "----\nMPI_ABORT was invoked on rank 0 in communicator MPI_COMM_WORLD\n"
    with pytest.raises(EngineRunError, match="input file"):
        engine.check_output(_record(tmp_path, banner, returncode=1))


def test_a_truncated_dump_is_a_parse_error(tmp_path):
    path = tmp_path / DUMP_FILE
    path.write_text("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS mm mm mm\n"
                    "0 1\n0 1\n0 1\nITEM: ATOMS id x y z vx vy vz omegax omegay omegaz "
                    "f_contact_force[1] f_contact_force[2] f_contact_force[3]\n"
                    "1 0 0 0 0 0 0 0 0 0 0 0 0\n")
    with pytest.raises(ParseError, match="truncated"):
        parse_dump(path, {})


@pytest.mark.parametrize("a, b", [(1, 2), (2, 1)])
def test_a_pair_listed_either_way_gives_the_force_on_the_smaller_id(engine, tmp_path, a, b):
    # under MPI a ghost pair comes as (2, 1), with the force on atom 2; the row must still
    # hold the force on sphere i = 1 by j = 2, and its normal force and tangential magnitude
    delta, f_n, f_t = 1e-6, 3.0, 0.5
    x = {1: -R + delta / 2, 2: R - delta / 2}
    force_on_a = {1: (-f_n, -f_t, 0.0), 2: (f_n, f_t, 0.0)}[a]
    (tmp_path / CONTACTS_FILE).write_text(
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n1\nITEM: BOX BOUNDS mm mm mm\n0 1\n0 1\n"
        "0 1\nITEM: ENTRIES c_pair_contacts[1] c_pair_contacts[2] c_pair_contacts[4] "
        "c_pair_contacts[5] c_pair_contacts[6] c_pair_contacts[7] \n"
        f"{a} {b} {' '.join(map(repr, force_on_a))} {delta!r} \n")
    table = pd.DataFrame({"step": [0, 0], "id": [1, 2], "x": [x[1], x[2]], "y": [0.0, 0.0],
                          "z": [0.0, 0.0]})
    row = pair_contacts(tmp_path, table, engine.plan(pair()), {}).iloc[0]
    assert (row["i"], row["j"], row["overlap_m"]) == (1, 2, delta)
    assert (row["fx_N"], row["fy_N"], row["fz_N"]) == (-f_n, -f_t, 0.0)
    assert (row["fn_N"], row["ft_N"]) == (f_n, f_t)


def test_read_parses_and_the_sanity_stage_judges(engine, tmp_path):
    sc = wall_impact()
    engine.render(sc).write(tmp_path)
    header = ("ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS mm mm mm\n"
              "0 1\n0 1\n0 1\nITEM: ATOMS id x y z vx vy vz omegax omegay omegaz "
              "f_contact_force[1] f_contact_force[2] f_contact_force[3] "
              "f_force_wall1[1] f_force_wall1[2] f_force_wall1[3]\n")
    rows = [header.format(step) + f"1 0 0 0.01 0 0 {v} 0 0 0 0 0 0 0 0 0\n"
            for step, v in ((0, -1), (sc.n_steps, "nan"))]
    (tmp_path / DUMP_FILE).write_text("".join(rows))
    traj = engine.read(tmp_path)  # the tables as written, a non-finite speed included
    assert traj.particles["vz_m_s"].isna().iloc[-1]
    with pytest.raises(UnstableRun, match="non-finite"):
        check_trajectory(traj, tmp_path, sc, engine.name)


def test_output_that_stops_before_the_last_step_is_an_unstable_run(engine, tmp_path):
    sc = wall_impact()
    bundle = engine.render(sc)
    bundle.write(tmp_path)
    (tmp_path / DUMP_FILE).write_text(
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS mm mm mm\n"
        "0 1\n0 1\n0 1\nITEM: ATOMS id x y z vx vy vz omegax omegay omegaz "
        "f_contact_force[1] f_contact_force[2] f_contact_force[3] "
        "f_force_wall1[1] f_force_wall1[2] f_force_wall1[3]\n"
        "1 0 0 0.01 0 0 -1 0 0 0 0 0 0 0 0 0\n")
    with pytest.raises(UnstableRun, match="stopped early"):
        engine.read(tmp_path)


# ============================================================================================
# real engine: what the conformance suite does not check on LIGGGHTS
# ============================================================================================
E_STAR_RIGID = th.contact_moduli(E, NU, math.inf, NU)[0]
E_STAR_PAIR = th.contact_moduli(E, NU, E, NU)[0]

#: elastic_impact on the rigid wall: the suite's geometry=sphere_wall, and Hooke there (the suite
#: runs the elastic Hooke impact between two spheres only).
RIGID_WALL_IMPACTS = {
    "hertz": {"geometry": "sphere_wall"},
    "hooke": {"geometry": "sphere_wall", "normal_model": "hooke",
              "normal_stiffness_N_m": "30000000.0"},
}
#: restitution_drop with Hooke at zero gravity (the suite runs Hooke restitution with gravity only).
HOOKE_AT_ZERO_GRAVITY = {"normal_model": "hooke", "normal_stiffness_N_m": "60000000.0",
                         "gravity_m_s2": "0.0", "drop_height_m": "0.0"}


@pytest.mark.engine
def test_the_installed_engine_reports_its_version(real_engine):
    assert real_engine.version().startswith("LIGGGHTS-PUBLIC 3.8")


@pytest.mark.engine
@pytest.mark.parametrize("model", sorted(RIGID_WALL_IMPACTS))
def test_an_elastic_impact_on_a_rigid_wall_meets_the_closer_tolerances_of_engines_md(
        real_engine, tmp_path, model):
    # docs/engines.md#measured-agreement: every rebound ratio 1.00000, and the wall type of
    # RIGID_WALL_FACTOR is exactly rigid: the Hertz t_c within 1e-4 (the case asks 1 %)
    r = run_case(real_engine, tmp_path, "elastic_impact", RIGID_WALL_IMPACTS[model],
                 f"rigid_wall_{model}")
    tighter = {"rebound_ratio": Tolerance(1e-4, "abs")}
    if model == "hertz":
        tighter["contact_time_s"] = Tolerance(1e-4)
    assert_meets_theory(r, tighter)


@pytest.mark.engine
def test_a_finite_wall_impact_uses_the_modulus_liggghts_mixes_for_the_wall_type(real_engine,
                                                                                tmp_path):
    case = get_case("elastic_impact")  # a wall of the sphere's material: E* = E / (2(1 - nu^2))
    same = {"wall_youngs_modulus_Pa": case.defaults["youngs_modulus_Pa"],
            "wall_poisson_ratio": case.defaults["poisson_ratio"]}
    r = run_case(real_engine, tmp_path, "elastic_impact", {"geometry": "sphere_wall", **same},
                 "finite_wall")
    assert_meets_theory(r)


@pytest.mark.engine
def test_a_pair_impact_reports_equal_and_opposite_contact_forces(real_engine, tmp_path):
    r = run_case(real_engine, tmp_path, "elastic_impact", {}, "pair")  # the suite's default
    a, b = r.traj.sphere(1), r.traj.sphere(2)
    assert (-a["fx_N"]).max() > 0.0
    np.testing.assert_allclose(a["fx_N"], -b["fx_N"], rtol=0.0,
                               atol=1e-9 * r.observed["max_normal_force_N"])
    assert r.observed["rebound_ratio"] == pytest.approx(1.0, abs=1e-4)  # docs/engines.md


@pytest.mark.engine
@pytest.mark.parametrize("label", sorted(CONTACT_FORCE_RUNS))
def test_the_contact_force_vectors_sum_to_each_spheres_contact_force(real_engine, tmp_path,
                                                                     label):
    # pairs from compute pair/gran/local (force on the first atom), walls from store_force
    case_name, overrides = CONTACT_FORCE_RUNS[label]
    assert_contact_forces_complete(run_case(real_engine, tmp_path, case_name, overrides, label))


@pytest.mark.engine
@pytest.mark.parametrize("arm", [
    {"restitution": "0.5"},
    {"restitution": "0.1"},  # overdamped, zeta* > 1: LIGGGHTS's Hooke can express it
    {"restitution": "0.5", "damping_law": "standard", "tension_at_separation": "true"},
], ids=["clamp_corrected", "clamp_corrected_overdamped", "standard_tension"])
def test_hooke_restitution_at_zero_gravity(real_engine, tmp_path, arm):
    # the case's time step resolves the dashpot (Case.default_dt: finer for the overdamped one)
    r = run_case(real_engine, tmp_path, "restitution_drop", {**HOOKE_AT_ZERO_GRAVITY, **arm},
                 "hooke_" + "_".join(arm.values()))
    assert_meets_theory(r)


@pytest.mark.engine
def test_clamped_standard_matches_the_measured_reference_of_engines_md(real_engine, tmp_path):
    # docs/engines.md#clamped-restitution-check: measured 0.4333 against the theory's 0.4342
    r = run_case(real_engine, tmp_path, "restitution_drop", clamped_restitution_check(RHO),
                 "engines_doc_0.4333")
    assert r.case.theory(r.params)["restitution_measured"].value == pytest.approx(0.4342,
                                                                                abs=1e-4)
    assert r.observed["restitution_measured"] == pytest.approx(0.4333, abs=1e-3)
    assert_meets_theory(r)


@pytest.mark.engine
def test_resting_sphere_reports_the_contact_force_not_the_net_force(real_engine, tmp_path):
    g = 9.81
    delta0 = th.hertz_static_overlap(MASS * g, E_STAR_RIGID, R)
    contact = ContactLaw(restitution=0.5, friction=0.5)
    sc = Scenario("rest", spheres=(Sphere(1, (0.0, 0.0, R - delta0), R, RHO, "sphere"),),
                  materials=materials(), contact=contact, dt_s=1e-6, duration_s=2e-3,
                  output_every=50, walls=(Wall(-1, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), "wall"),),
                  gravity_m_s2=(0.0, 0.0, -g))
    p = run(real_engine, sc, tmp_path, "rest").sphere(1)
    np.testing.assert_allclose(p["fz_N"], MASS * g, rtol=1e-6)
    np.testing.assert_allclose(p["z_m"], R - delta0, rtol=0, atol=1e-12)
    assert np.all(p["vz_m_s"].abs() < 1e-9)


@pytest.mark.engine
def test_a_ramped_load_accelerates_a_free_sphere_and_is_not_in_the_force(real_engine, tmp_path):
    # F(t) = 0 until 1 ms, ramps to 2 N at 3 ms, then held; no contacts, no gravity.
    load = Load(1, (0.0, 1.0, 0.0), (0.0, 1e-3, 3e-3, 4e-3), (0.0, 0.0, 2.0, 2.0))
    sc = Scenario("load", spheres=(Sphere(1, (0.0, 0.0, 0.0), R, RHO, "sphere"),),
                  materials=materials(), contact=ContactLaw(), dt_s=1e-6, duration_s=5e-3,
                  output_every=100, loads=(load,))
    p = run(real_engine, sc, tmp_path, "load").sphere(1)
    t = p["t_s"].to_numpy()

    def velocity(t):  # integral of F/m
        ramp = np.clip(t - 1e-3, 0, 2e-3)
        return (1000.0 * ramp**2 / 2 + 2.0 * np.clip(t - 3e-3, 0, None)) / MASS

    np.testing.assert_allclose(p["vy_m_s"], velocity(t), rtol=2e-3, atol=1e-6 * velocity(t)[-1])
    assert np.all(p["fy_N"] == 0.0)


@pytest.mark.engine
def test_fixed_sphere_stays_put_and_reports_its_contact_force(real_engine, tmp_path):
    g = 9.81
    delta0 = th.hertz_static_overlap(MASS * g, E_STAR_PAIR, R / 2)
    spheres = (Sphere(1, (0.0, 0.0, 0.0), R, RHO, "sphere", fixed=True),
               Sphere(2, (0.0, 0.0, 2 * R - delta0), R, RHO, "sphere"))
    sc = Scenario("fixed", spheres=spheres, materials=materials(),
                  contact=ContactLaw(restitution=0.5, friction=0.5), dt_s=1e-6,
                  duration_s=2e-3, output_every=100, gravity_m_s2=(0.0, 0.0, -g))
    traj = run(real_engine, sc, tmp_path, "fixed")
    bottom, top = traj.sphere(1), traj.sphere(2)
    assert np.all(bottom[["x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s"]].to_numpy()
                  == [0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(top["fz_N"], MASS * g, rtol=1e-5)
    np.testing.assert_allclose(bottom["fz_N"], -MASS * g, rtol=1e-5)
    np.testing.assert_allclose(top["z_m"], 2 * R - delta0, atol=1e-12)


@pytest.mark.engine
def test_a_fixed_sphere_is_an_infinitely_heavy_partner(real_engine, tmp_path):
    # moving sphere hits a fixed one: m* = m (not m/2), R* = R/2, E* = E/(2(1-nu^2))
    v = 1.0
    elastic = th.hertz_impact(E_STAR_PAIR, R / 2, MASS, v)
    spheres = (Sphere(1, (0.0, 0.0, 0.0), R, RHO, "sphere", fixed=True),
               Sphere(2, (2 * R + GAP, 0.0, 0.0), R, RHO, "sphere", velocity_m_s=(-v, 0.0, 0.0)))
    sc = Scenario("fixed_partner", spheres=spheres, materials=materials(), contact=ContactLaw(),
                  dt_s=elastic.contact_time_s / 200,
                  duration_s=1.6 * elastic.contact_time_s + GAP / v)
    traj = run(real_engine, sc, tmp_path, "fixed_partner")
    case = get_case("elastic_impact")  # its observables of the first two spheres' contact
    params = case.resolve({})
    references = {name: Reference(getattr(elastic, name)) for name in
                  ("contact_time_s", "max_overlap_m", "max_normal_force_N", "rebound_ratio")}
    assert_within(case, params, case.observe(traj, sc, params), references)
    bottom, top = traj.sphere(1), traj.sphere(2)
    assert np.all(bottom["x_m"] == 0.0)
    np.testing.assert_allclose(bottom["fx_N"], -top["fx_N"], rtol=0.0,
                               atol=1e-9 * elastic.max_normal_force_N)


@pytest.mark.engine
def test_output_has_step_zero_and_the_last_step_at_consistent_times(real_engine, tmp_path):
    sc = wall_impact(output_every=7)
    assert sc.n_steps % 7
    traj = run(real_engine, sc, tmp_path, "output_steps")
    t = np.sort(traj.particles["t_s"].unique())
    assert t[0] == 0.0
    assert t[-1] == pytest.approx(sc.n_steps * sc.dt_s, rel=1e-15)
    assert (tmp_path / "output_steps" / FINAL_DUMP_FILE).exists()
    assert len(t) == sc.n_steps // 7 + 2
    # the initial row is the initial state
    p = traj.sphere(1)
    assert p["vz_m_s"].iloc[0] == -1.0 and p["z_m"].iloc[0] == sc.spheres[0].position_m[2]
    e = traj.energy
    measured = ["kinetic_J", "rotational_J", "potential_J"]
    assert not e.empty and np.isfinite(e[measured].to_numpy()).all()
    # LIGGGHTS reports no spring or dissipated energy: "not provided", never a residual
    assert e[["elastic_J", "dissipated_J"]].isna().all().all()
    assert e["kinetic_J"].iloc[0] == pytest.approx(0.5 * MASS)
    # the log's loop time, for workbench bench
    seconds, how = real_engine.stepping_time(tmp_path / "output_steps")
    assert seconds is not None and seconds > 0.0 and LOG_FILE in how


@pytest.mark.engine
def test_the_servo_deforms_the_box_by_the_law_from_the_pressure_of_the_steps_forces(
        real_engine, tmp_path):
    """The periodic lattice, output every step: a cell-table row holds the box after that
    step's deformation and the pressure of that step's forces, which were computed in the box
    of the row before. So the pressure is the lattice's Hertz stress of the previous row's box
    (pair gran tallies the virial compute pressure reads), and each length grew by
    clip(g (p − p*)/p*, ±ε̇_max) dt of the row's own pressure, through the clipped start and
    the proportional approach (own_solver.periodic.servo_strain_rate, the law's one home). At
    t = 0 (nothing deformed yet) the Love–Weber stress of the contacts table, every pair across
    a face in it once with its image's branch, is the box's stress."""
    sc = periodic_lattice(LATTICE_MATERIAL, R, RHO, LATTICE_E_STAR)
    check_the_servo_law(run(real_engine, sc, tmp_path, "periodic_lattice"), sc, LATTICE_E_STAR)


@pytest.mark.engine
def test_periodic_compression_reaches_the_target_and_love_weber_equals_the_box_stress(
        real_engine, tmp_path):
    """The case's acceptance on LIGGGHTS at 32 spheres (own's set-up in
    tests/cases/test_periodic_compression.py): the servo holds the box within 1 % of the target
    by both stresses, the Love–Weber stress of the contacts table equals LIGGGHTS's box stress
    within 0.1 % (the contacts table's forces are recomputed at the output step, after that
    step's deformation), every theory check passes, and the cell table has a row at every
    output time from t = 0, where the gas is at rest in its initial cell."""
    periodic_compression_acceptance(real_engine, tmp_path)


@pytest.mark.engine
def test_a_missing_input_file_is_an_engine_error(real_engine, tmp_path):
    bundle = real_engine.render(wall_impact())
    bundle = dataclasses.replace(bundle, entry="does-not-exist.in")
    with pytest.raises(EngineRunError, match="input file"):
        real_engine.run(bundle, tmp_path / "missing")


@pytest.mark.engine
def test_an_input_liggghts_refuses_is_an_engine_error_with_its_message(real_engine, tmp_path):
    bundle = real_engine.render(wall_impact())
    files = dict(bundle.files)
    files["in.liggghts"] = files["in.liggghts"].replace("hard_particles  yes\n", "")
    bundle = dataclasses.replace(bundle, files=files)
    with pytest.raises(EngineRunError, match="youngsModulus"):
        real_engine.run(bundle, tmp_path / "refused")
