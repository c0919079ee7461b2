"""YADE adapter: the plan, the rendered bundle (golden data file and entry script), native
parameters, support, and real-engine physics against closed forms (docs/theory.md), on the
installed YADE 2023.02a. The driver's pure parts are tested in test_yade_driver.py.

Regenerate the golden files with ``WORKBENCH_REGEN_GOLDEN=1``: ``golden/yade/<case>.json`` is
the driver's data file of each case and ``golden/yade/run.py`` the entry script. The driver's
source (copied into every bundle) is not a golden: its own tests cover it, and the bundle test
checks the copy is the package's file.
"""

from __future__ import annotations

import dataclasses
import json
import math
import threading
import time
from pathlib import Path

import jinja2
import numpy as np
import pytest
from case_runs import periodic_compression_acceptance
from golden_compare import check_golden

from own_solver.materials import contact_moduli
from own_solver.normal import hertz_force
from workbench import damping
from workbench.cases import get_case
from workbench.cases.theory import hertz_impact, hertz_impact_history, hertz_static_overlap
from workbench.engines import yade_driver
from workbench.engines.base import InputBundle, Unsupported
from workbench.engines.sanity import check_trajectory
from workbench.engines.yade import (
    DATA_FILE,
    DRIVER_FILE,
    RIGID_WALL_FACTOR,
    TIMING_FILE,
    YadeEngine,
    YadePlan,
    _environment,
    servo_source,
)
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


def effective_modulus(e1, nu1, e2, nu2):
    return contact_moduli(e1, nu1, e2, nu2)[0]


def effective_shear_modulus(e1, nu1, e2, nu2):
    return contact_moduli(e1, nu1, e2, nu2)[1]

GOLDEN = Path(__file__).parent / "golden" / "yade"
TIMINGS: dict[str, float] = {}
RESULTS: list[tuple[str, float, float]] = []


def measured(name: str, value: float, reference: float) -> float:
    """Record a measured value against its reference for the summary printed at the end."""
    RESULTS.append((name, float(value), float(reference)))
    return float(value)

# Glass-like sphere (docs/engines.md#clamped-restitution-check): R = 4 mm, E = 70 GPa.
R, RHO, E, NU = 0.004, 2500.0, 7.0e10, 0.28
MASS = 4.0 / 3.0 * math.pi * R**3 * RHO
GLASS = Material("glass", E, NU)
RIGID = Material("rigid", math.inf, NU)
FLOOR = Wall(-1, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), "rigid")
PERIODIC = get_case("periodic_compression")


@pytest.fixture(scope="module")
def engine() -> YadeEngine:
    return YadeEngine()


@pytest.fixture(scope="module", autouse=True)
def report_timings():
    yield
    if RESULTS:
        print("\nYADE measured vs reference:")
        for name, value, ref in RESULTS:
            err = (value - ref) / ref if ref else value - ref
            print(f"  {name:48s} {value:14.7g} {ref:14.7g} {100 * err:+9.4f} %")
    if TIMINGS:
        print("\nYADE wall time per run (s):")
        for label, wall in TIMINGS.items():
            print(f"  {label:40s} {wall:6.2f}")


def sphere(i, pos, vel=(0.0, 0.0, 0.0), fixed=False, radius=R, material="glass",
           omega=(0.0, 0.0, 0.0), density=RHO):
    return Sphere(i, pos, radius, density, material, velocity_m_s=vel, fixed=fixed,
                  angular_velocity_rad_s=omega)


def wall_impact(restitution=1.0, law="clamp_corrected", v=1.0, steps_per_tc=200,
                materials=(GLASS, RIGID), model="hertz", k_n=None, gravity=(0.0, 0.0, 0.0),
                dt=None, force_dt=False, span=None):
    wall_mat = next(m for m in materials if m.name == FLOOR.material)
    e_star = effective_modulus(E, NU, wall_mat.youngs_modulus_Pa, wall_mat.poisson_ratio)
    tc = hertz_impact(e_star, R, MASS, v).contact_time_s if model == "hertz" else \
        math.pi * math.sqrt(MASS / k_n)
    return Scenario(
        name="wall_impact", spheres=(sphere(1, (0.0, 0.0, R + 0.05 * v * tc), (0.0, 0.0, -v)),),
        materials=materials, walls=(FLOOR,), gravity_m_s2=gravity,
        contact=ContactLaw(normal_model=model, restitution=restitution, damping_law=law,
                           normal_stiffness_N_m=k_n),
        dt_s=dt or tc / steps_per_tc, duration_s=(span or (1.4 if restitution == 1 else 3.0)) * tc,
        output_every=1, force_dt=force_dt)


def pair_impact(restitution=1.0, law="clamp_corrected", v=0.5, steps_per_tc=200, model="hertz",
                k_n=None):
    """Two identical spheres approaching head-on, each at v (relative speed 2v)."""
    e_star = effective_modulus(E, NU, E, NU)
    tc = hertz_impact(e_star, R / 2, MASS / 2, 2 * v).contact_time_s if model == "hertz" else \
        math.pi * math.sqrt(MASS / 2 / k_n)
    gap = 0.05 * v * tc
    return Scenario(
        name="pair_impact",
        spheres=(sphere(1, (-R - gap, 0.0, 0.0), (v, 0.0, 0.0)),
                 sphere(2, (R + gap, 0.0, 0.0), (-v, 0.0, 0.0))),
        materials=(GLASS,),
        contact=ContactLaw(normal_model=model, restitution=restitution, damping_law=law,
                           normal_stiffness_N_m=k_n),
        dt_s=tc / steps_per_tc, duration_s=(1.4 if restitution == 1 else 3.0) * tc,
        output_every=1)


def run(engine: YadeEngine, scenario: Scenario, tmp_path: Path, label: str):
    """Run, read and the runner's sanity stage, as the runner does."""
    t0 = time.perf_counter()
    record = engine.run(engine.render(scenario), tmp_path / label)
    traj = check_trajectory(engine.read(record.workdir), record.workdir, scenario, engine.name)
    TIMINGS[label] = time.perf_counter() - t0
    return traj, record.workdir


def contact_phase(t, overlap):
    """Interpolated start and end of the first contact (overlap zero crossings)."""
    inside = overlap > 0
    k0 = int(np.argmax(inside))
    k1 = k0 + int(np.argmax(~inside[k0:]))
    assert k0 > 0 and k1 > k0, "the contact did not start and end inside the run"
    t_start = t[k0 - 1] + (t[k0] - t[k0 - 1]) * (-overlap[k0 - 1]) / (overlap[k0] - overlap[k0 - 1])
    t_end = t[k1 - 1] + (t[k1] - t[k1 - 1]) * overlap[k1 - 1] / (overlap[k1 - 1] - overlap[k1])
    return t_start, t_end, k0, k1


# --- pure: templates, rendering, mapping ----------------------------------------------------

def test_templates_are_strict_undefined_values_are_errors():
    with pytest.raises(jinja2.UndefinedError):
        _environment().get_template("run.py.j2").render()


def test_render_is_pure_and_carries_the_scenario(engine, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    bundle = engine.render(wall_impact())
    assert set(bundle.files) == {"run.py", DRIVER_FILE, yade_driver.LOADS_FILE, DATA_FILE,
                                 "scenario.json"}
    assert bundle.entry == "run.py"
    assert list(tmp_path.iterdir()) == []
    assert Scenario.from_json(bundle.files["scenario.json"]) == wall_impact()


def test_the_bundle_carries_the_packaged_driver_and_the_plan_as_data(engine):
    sc = wall_impact(restitution=0.5)
    p = engine.plan(sc)
    bundle = engine.render_plan(p)
    assert bundle.files[DRIVER_FILE] == Path(yade_driver.__file__).read_text(encoding="utf-8")
    data = json.loads(bundle.files[DATA_FILE])
    assert data["format"] == yade_driver.FORMAT
    assert data["dt_s"] == sc.dt_s and data["n_steps"] == sc.n_steps
    assert data["betan"] == p.betan and data["law"] == "hertz"
    assert data["spheres"][0]["center_m"] == list(sc.spheres[0].position_m)
    assert data["walls"] == [{"id": -1, "position_m": 0.0, "axis": 2, "sense": 1, "material": 1}]
    # the data file holds exactly the plan's fields (the scenario travels in scenario.json),
    # the naive translation's two only when they depart from the faithful input, the periodic
    # cell only in a periodic run
    fields = {f.name for f in dataclasses.fields(YadePlan)} - {"scenario", "native", "periodic"}
    assert set(data) == fields - {"wall_hertzian", "en"} | {"format"}
    naive = json.loads(engine.render(dataclasses.replace(sc, translation="naive")).files[
        DATA_FILE])
    assert set(naive) == fields | {"format"}
    assert naive["wall_hertzian"] is False and naive["en"] == sc.contact.restitution
    assert engine.render(sc).files == bundle.files


def test_plan_is_frozen_si_numbers_and_reports_what_is_rendered(engine):
    sc = bonded_chain(n_spheres=4, load_mode="cantilever", tip_load=0.2)
    p = engine.plan(sc)
    assert isinstance(p, YadePlan) and p.scenario == sc
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.dt_s = 1.0
    assert engine.native_parameters(sc) == dict(p.native)
    assert all(isinstance(v, (float, bool)) for m in p.materials for _, v in m.args)
    assert p.materials[0].kind == "CohFrictMat"
    assert dict(p.materials[0].args)["young"] == p.native["cohfrict_young"]
    # the load as its breakpoints: the driver evaluates own_solver's piecewise_linear on them
    (load,) = p.loads
    assert (load.times_s, load.forces_N) == (sc.loads[0].times_s, sc.loads[0].forces_N)


def test_declared_style_models_and_capabilities(engine):
    assert engine.style == ("tab:orange", "-.")
    assert engine.models["bond_failure"].name == "force_only"
    assert "never break" in engine.models["bond_failure"].description
    assert "bond_failure:force_only" in engine.capabilities()
    assert "hertz-mindlin" in engine.capabilities()


def test_stepping_time_reads_the_drivers_timing_marks(engine, tmp_path):
    assert engine.stepping_time(tmp_path)[0] is None
    (tmp_path / TIMING_FILE).write_text(json.dumps(
        yade_driver.timing_record({"start": 10.0, "end": 12.5}, 100)))
    wall, how = engine.stepping_time(tmp_path)
    assert wall == 2.5 and "perf_counter" in how
    (tmp_path / TIMING_FILE).write_text(json.dumps(yade_driver.timing_record({"start": 1.0}, 9)))
    wall, how = engine.stepping_time(tmp_path)
    assert wall is None and "stopped" in how


def test_command_is_yade_without_gui_exiting_after_the_script_on_one_thread(engine, tmp_path):
    argv = engine.command(InputBundle("yade", {"run.py": ""}, "run.py"), tmp_path)
    assert argv[1:] == ["-j1", "-n", "-x", "run.py"]


def _golden_cases():
    hooke_k = 2.0e5
    cantilever = bonded_chain(n_spheres=4, load_mode="cantilever", tip_load=0.2,
                              duration=0.01)
    return {
        "hertz_wall_impact": wall_impact(restitution=0.5),
        "hooke_pair": pair_impact(restitution=0.5, model="hooke", k_n=hooke_k),
        "bonded_cantilever": cantilever,
    }


@pytest.mark.parametrize("name", ["bonded_cantilever", "hertz_wall_impact", "hooke_pair"])
def test_rendered_data_matches_golden(engine, name):
    text = engine.render(_golden_cases()[name]).files[DATA_FILE]
    check_golden(text, GOLDEN / f"{name}.json")


def test_rendered_entry_script_matches_golden(engine):
    texts = {engine.render(sc).files["run.py"] for sc in _golden_cases().values()}
    assert len(texts) == 1          # the entry script only names the files
    check_golden(texts.pop(), GOLDEN / "run.py")


def test_rendered_files_are_valid_python_and_json(engine):
    for sc in _golden_cases().values():
        files = engine.render(sc).files
        compile(files["run.py"], "run.py", "exec")
        compile(files[DRIVER_FILE], DRIVER_FILE, "exec")
        assert json.loads(files[DATA_FILE])["n_steps"] == sc.n_steps


def test_native_parameters_hertz_give_betan_from_zeta_and_a_rigid_wall_modulus(engine):
    p = engine.native_parameters(wall_impact(restitution=0.5))
    # docs/engines.md#yade-hertz-mindlin-damping: clamped e = 0.5, exact zeta* -> beta_n = 0.2330.
    assert p["betan"] == pytest.approx(0.2330, abs=5e-5)
    assert p["betan"] == pytest.approx(math.sqrt(5 / 6) * damping.zeta_clamp_corrected(0.5),
                                       rel=1e-15)
    assert p["betas"] == p["betan"]
    assert p["young_wall_rigid"] == RIGID_WALL_FACTOR * E
    assert p["frictionAngle"] == 0.0 and p["dt"] == wall_impact(restitution=0.5).dt_s
    assert p["kno_sphere_wall"] == pytest.approx(4 / 3 * E / (1 - NU**2) * math.sqrt(R), rel=1e-8)
    # hertzian wall radius 1e8 R: R* = R (1 - 1e-8)
    assert p["kso_sphere_wall"] == pytest.approx(8 * E / (2 * (1 + NU)) / (2 - NU) * math.sqrt(R),
                                                 rel=1e-8)
    std = engine.native_parameters(wall_impact(restitution=0.5, law="standard"))
    assert std["betan"] == pytest.approx(math.sqrt(5 / 6) * damping.zeta_standard(0.5), rel=1e-15)


def test_native_parameters_without_tangential_damping_set_betas_zero(engine):
    sc = wall_impact(restitution=0.5)
    sc = Scenario(**{**sc.__dict__, "contact": ContactLaw(restitution=0.5,
                                                           tangential_damping=False)})
    assert engine.native_parameters(sc)["betas"] == 0.0
    assert json.loads(engine.render(sc).files[DATA_FILE])["betas"] == 0.0


def test_native_parameters_hooke_give_series_constants_that_combine_to_k_and_c(engine):
    k = 2.0e5
    p = engine.native_parameters(wall_impact(restitution=0.5, model="hooke", k_n=k))
    zeta = damping.zeta_clamp_corrected(0.5)

    def series(a, b):
        return a * b / (a + b)

    assert series(p["viscel_kn_material"], p["viscel_kn_material"]) == pytest.approx(k)
    assert series(p["viscel_cn_sphere"], p["viscel_cn_sphere"]) == pytest.approx(
        2 * zeta * math.sqrt(MASS / 2 * k), rel=1e-14)
    assert series(p["viscel_cn_sphere"], p["viscel_cn_wall"]) == pytest.approx(
        2 * zeta * math.sqrt(MASS * k), rel=1e-14)


def test_native_parameters_bonds_map_the_parallel_bond_beam(engine):
    sc = bonded_chain(n_spheres=4, load_mode="tension", radius_ratio=0.5)
    bm = sc.bond_material
    p = engine.native_parameters(sc)
    lb, rb = 0.02, 0.005           # bonded_chain: radius 0.01 m, touching spheres
    area, inertia = math.pi * rb**2, math.pi * rb**4 / 4
    g_b = bm.shear_modulus_Pa
    assert p["cohfrict_kn"] == pytest.approx(bm.youngs_modulus_Pa * area / lb, rel=1e-13)
    assert p["cohfrict_ks"] == pytest.approx(g_b * area / lb, rel=1e-13)
    assert p["cohfrict_kr"] == pytest.approx(bm.youngs_modulus_Pa * inertia / lb, rel=1e-13)
    assert p["cohfrict_ktw"] == pytest.approx(g_b * 2 * inertia / lb, rel=1e-13)
    assert p["cohfrict_normalAdhesion"] == pytest.approx(bm.tensile_strength_Pa * area, rel=1e-13)
    assert p["cohfrict_shearAdhesion"] == pytest.approx(bm.shear_strength_Pa * area, rel=1e-13)
    # docs/theory.md#yade-cohesive-bonds for R_b = R, L_b = 2R: young = pi E / 2,
    # poisson = G / E, alphaKr = 1/(4 p).
    full = engine.native_parameters(bonded_chain(n_spheres=4, load_mode="tension"))
    assert full["cohfrict_young"] == pytest.approx(math.pi * bm.youngs_modulus_Pa / 2, rel=1e-14)
    assert full["cohfrict_poisson"] == pytest.approx(1 / (2 * (1 + bm.poisson_ratio)), rel=1e-14)
    assert full["cohfrict_alphaKr"] == pytest.approx(1 / (4 * full["cohfrict_poisson"]), rel=1e-14)
    assert "bending" in p["bond_break"]


@pytest.mark.parametrize("change, words", [
    (dict(contact=ContactLaw(restitution=0.5, damping_law="standard",
                             tension_at_separation=True)), "clamps"),
    (dict(contact=ContactLaw(restitution=0.5, rolling_friction=0.1)), "rolling"),
    (dict(walls=(Wall(-1, (0, 0, 0), (0.0, 0.6, 0.8), "rigid"),)), "axis-aligned"),
    (dict(capillary=Capillary(1e-9, 0.07)), "liquid"),
])
def test_unsupported_features_say_why(engine, change, words):
    sc = Scenario(**{**wall_impact().__dict__, **change})
    support = engine.supports(sc)
    assert not support and words in support.reason
    with pytest.raises(Unsupported, match=words):
        engine.plan(sc)
    with pytest.raises(Unsupported):
        engine.render(sc)


def test_hooke_with_damping_and_unequal_masses_is_unsupported(engine):
    sc = pair_impact(restitution=0.5, model="hooke", k_n=2e5)
    heavy = Sphere(2, sc.spheres[1].position_m, R, 2 * RHO, "glass",
                   velocity_m_s=sc.spheres[1].velocity_m_s)
    sc2 = Scenario(**{**sc.__dict__, "spheres": (sc.spheres[0], heavy)})
    assert not engine.supports(sc2) and "same mass" in engine.supports(sc2).reason
    elastic = Scenario(**{**sc2.__dict__, "contact": ContactLaw(
        normal_model="hooke", restitution=1.0, normal_stiffness_N_m=2e5)})
    assert engine.supports(elastic)


def test_bonded_scenarios_with_walls_or_unequal_radii_are_unsupported(engine):
    sc = bonded_chain(n_spheres=3, load_mode="tension")
    with_wall = Scenario(**{**sc.__dict__, "walls": (FLOOR,), "materials":
                            sc.materials + (RIGID,)})
    assert not engine.supports(with_wall) and "walls" in engine.supports(with_wall).reason
    big = Sphere(3, sc.spheres[2].position_m, 1.5 * sc.spheres[2].radius_m, RHO, "bond_spheres")
    uneven = Scenario(**{**sc.__dict__, "spheres": sc.spheres[:2] + (big,)})
    assert not engine.supports(uneven) and "same radius" in engine.supports(uneven).reason


def test_a_periodic_cell_is_rendered_with_its_servo_and_reported_in_yades_terms(engine):
    """docs/engines.md#yade-periodic-cell: the data file's ``periodic`` (the cell, homoDeform
    2, the servo's numbers), own_solver's servo law in the bundle, the native parameters; a
    scenario without a cell carries none of them (its input and run key are unchanged)."""
    sc = PERIODIC.build({"n_particles": 40})
    assert engine.supports(sc).ok and "periodic-cell" in engine.capabilities()
    bundle = engine.render(sc)
    data = json.loads(bundle.files[DATA_FILE])
    cell = sc.periodic
    assert data["periodic"] == {"lengths_m": list(cell.lengths_m), "homoDeform": 2,
                                "target_mean_stress_Pa": cell.target_mean_stress_Pa,
                                "servo_gain_1_s": cell.servo_gain_1_s,
                                "max_strain_rate_1_s": cell.max_strain_rate_1_s}
    assert data["walls"] == [] and data["gravity_m_s2"] == [0.0, 0.0, 0.0]
    assert bundle.files[yade_driver.SERVO_FILE] == servo_source()
    native = engine.native_parameters(sc)
    assert [native[f"periodic.lengths_m[{a}]"] for a in "xyz"] == list(cell.lengths_m)
    assert (native["periodic.servo.target_mean_stress_Pa"], native["periodic.servo.gain_1_s"],
            native["periodic.servo.max_strain_rate_1_s"]) == (1e4, 10.0, 10.0)
    assert native["periodic.O.cell.homoDeform"] == 2
    plain = engine.render(wall_impact())
    assert yade_driver.SERVO_FILE not in plain.files
    assert "periodic" not in json.loads(plain.files[DATA_FILE])
    assert not any(k.startswith("periodic.") for k in engine.native_parameters(wall_impact()))


# --- real engine ----------------------------------------------------------------------------

@pytest.mark.engine
def test_version_is_parsed_from_yade(engine):
    assert engine.available(), engine.availability().reason
    assert engine.version() == "2023.02a"


@pytest.mark.engine
def test_hertz_sphere_on_rigid_wall_matches_closed_form(engine, tmp_path):
    sc = wall_impact()
    traj, _ = run(engine, sc, tmp_path, "hertz_wall_elastic")
    p = traj.sphere(1)
    t, z, vz, fz = (p[c].to_numpy() for c in ("t_s", "z_m", "vz_m_s", "fz_N"))
    overlap = R - z
    e_star = effective_modulus(E, NU, RIGID.youngs_modulus_Pa, RIGID.poisson_ratio)
    th = hertz_impact(e_star, R, MASS, 1.0)
    t0, t1, k0, k1 = contact_phase(t, overlap)
    tc = th.contact_time_s
    assert measured("hertz wall t_c", t1 - t0, tc) == pytest.approx(tc, rel=1e-2)
    assert measured("hertz wall delta_max", overlap.max(), th.max_overlap_m) == pytest.approx(
        th.max_overlap_m, rel=5e-3)
    f_max = th.max_normal_force_N
    assert measured("hertz wall F_max", fz.max(), f_max) == pytest.approx(f_max, rel=5e-3)
    assert measured("hertz wall rebound ratio", np.interp(t1, t, vz) / -np.interp(t0, t, vz),
                    1.0) == pytest.approx(1.0, rel=5e-3)
    # Realigned rows: the force is the Hertz force of the same row's position, at every step.
    inside = overlap > 0
    np.testing.assert_allclose(fz[inside], hertz_force(e_star, R, overlap[inside]), rtol=1e-6)
    # The force-time curve follows the Hertz ODE solution started at the first contact.
    t_ode, _, f_ode = hertz_impact_history(e_star, R, MASS, 1.0, n=4000)
    curve = np.interp(t[k0:k1] - t0, t_ode, f_ode)
    assert np.max(np.abs(fz[k0:k1] - curve)) < 2e-3 * th.max_normal_force_N
    # The contacts table carries the same overlap and force.
    c = traj.contacts[traj.contacts["j"] == -1]
    peak = c.loc[c["fn_N"].idxmax()]
    assert peak["fn_N"] == pytest.approx(fz.max(), rel=1e-12) and peak["i"] == 1


@pytest.mark.engine
def test_hertz_sphere_sphere_head_on_matches_closed_form(engine, tmp_path):
    traj, _ = run(engine, pair_impact(), tmp_path, "hertz_pair_elastic")
    a, b = traj.sphere(1), traj.sphere(2)
    t = a["t_s"].to_numpy()
    overlap = 2 * R - (b["x_m"] - a["x_m"]).to_numpy()
    th = hertz_impact(effective_modulus(E, NU, E, NU), R / 2, MASS / 2, 1.0)
    t0, t1, _, _ = contact_phase(t, overlap)
    tc = th.contact_time_s
    assert measured("hertz pair t_c", t1 - t0, tc) == pytest.approx(tc, rel=1e-2)
    assert measured("hertz pair delta_max", overlap.max(), th.max_overlap_m) == pytest.approx(
        th.max_overlap_m, rel=5e-3)
    assert measured("hertz pair F_max", (-a["fx_N"]).max(), th.max_normal_force_N) == pytest.approx(
        th.max_normal_force_N, rel=5e-3)
    np.testing.assert_allclose(a["fx_N"], -b["fx_N"], atol=1e-9 * th.max_normal_force_N)
    vrel = (b["vx_m_s"] - a["vx_m_s"]).to_numpy()
    assert measured("hertz pair rebound ratio", np.interp(t1, t, vrel) / -np.interp(t0, t, vrel),
                    1.0) == pytest.approx(1.0, rel=5e-3)


@pytest.mark.engine
def test_dissimilar_finite_wall_uses_standard_effective_moduli(engine, tmp_path):
    """The installed Mindlin mixes E* and G* by the standard rules (not the 2019 averages)."""
    soft = Material("rigid", 2.5e10, 0.2)      # the floor's material, now finite
    sc = wall_impact(materials=(GLASS, soft))
    traj, workdir = run(engine, sc, tmp_path, "hertz_finite_wall")
    back = engine.readback(workdir)["sphere_wall"]
    e_star = effective_modulus(E, NU, 2.5e10, 0.2)
    g_star = effective_shear_modulus(E, NU, 2.5e10, 0.2)
    r_star = R * 1e8 * R / (R + 1e8 * R)
    assert back["kno"] == pytest.approx(4 / 3 * e_star * math.sqrt(r_star), rel=1e-12)
    assert back["kso"] == pytest.approx(8 * g_star * math.sqrt(r_star), rel=1e-12)
    p = traj.sphere(1)
    t0, t1, _, _ = contact_phase(p["t_s"].to_numpy(), R - p["z_m"].to_numpy())
    tc = hertz_impact(e_star, R, MASS, 1.0).contact_time_s
    assert measured("hertz finite wall t_c", t1 - t0, tc) == pytest.approx(tc, rel=1e-2)


def measured_restitution(traj, axis="z"):
    p = traj.sphere(1)
    t, x, v = p["t_s"].to_numpy(), p[f"{axis}_m"].to_numpy(), p[f"v{axis}_m_s"].to_numpy()
    t0, t1, _, _ = contact_phase(t, R - x)
    return -np.interp(t1, t, v) / np.interp(t0, t, v)


@pytest.mark.engine
@pytest.mark.parametrize("law, e_in", [("clamp_corrected", 0.5), ("clamp_corrected", 0.2),
                                       ("standard", 0.5)])
def test_hertz_restitution_on_a_wall_is_the_clamped_value_of_the_damping_law(engine, tmp_path,
                                                                             law, e_in):
    traj, workdir = run(engine, wall_impact(restitution=e_in, law=law), tmp_path,
                        f"hertz_e_{law}_{e_in}")
    expected = damping.expected_restitution(e_in, law, False)
    assert measured(f"hertz wall e ({law}, e={e_in})", measured_restitution(traj),
                    expected) == pytest.approx(expected, rel=5e-3)
    assert engine.readback(workdir)["sphere_wall"]["betan"] == pytest.approx(
        math.sqrt(5 / 6) * damping.damping_ratio(e_in, law), rel=1e-15)
    assert traj.contacts["fn_N"].min() >= 0.0           # YADE never pulls
    if law == "standard":
        assert expected == pytest.approx(0.5503, abs=1e-4)


@pytest.mark.engine
def test_hertz_restitution_between_two_spheres(engine, tmp_path):
    traj, _ = run(engine, pair_impact(restitution=0.5), tmp_path, "hertz_pair_e")
    a, b = traj.sphere(1), traj.sphere(2)
    t = a["t_s"].to_numpy()
    overlap = 2 * R - (b["x_m"] - a["x_m"]).to_numpy()
    vrel = (b["vx_m_s"] - a["vx_m_s"]).to_numpy()
    t0, t1, _, _ = contact_phase(t, overlap)
    e = np.interp(t1, t, vrel) / -np.interp(t0, t, vrel)
    assert measured("hertz pair e (clamp_corrected, e=0.5)", e, 0.5) == pytest.approx(0.5,
                                                                                     rel=5e-3)


@pytest.mark.engine
@pytest.mark.parametrize("geometry", ["wall", "pair"])
def test_hooke_gives_k_n_and_the_clamped_restitution(engine, tmp_path, geometry):
    k = 2.0e5
    if geometry == "wall":
        sc, m_star = wall_impact(restitution=0.5, model="hooke", k_n=k), MASS
    else:
        sc, m_star = pair_impact(restitution=0.5, model="hooke", k_n=k), MASS / 2
    traj, workdir = run(engine, sc, tmp_path, f"hooke_{geometry}")
    back = engine.readback(workdir)["sphere_wall" if geometry == "wall" else "sphere_sphere"]
    zeta = damping.zeta_clamp_corrected(0.5)
    assert back["kn"] == pytest.approx(k, rel=1e-12)
    assert back["cn"] == pytest.approx(2 * zeta * math.sqrt(m_star * k), rel=1e-12)
    if geometry == "wall":
        e = measured_restitution(traj)
        # elastic rows: f = k delta + c v, never negative
        assert traj.contacts["fn_N"].min() >= 0.0
    else:
        a, b = traj.sphere(1), traj.sphere(2)
        t = a["t_s"].to_numpy()
        overlap = 2 * R - (b["x_m"] - a["x_m"]).to_numpy()
        vrel = (b["vx_m_s"] - a["vx_m_s"]).to_numpy()
        t0, t1, _, _ = contact_phase(t, overlap)
        e = np.interp(t1, t, vrel) / -np.interp(t0, t, vrel)
    assert measured(f"hooke {geometry} e (clamp_corrected, e=0.5)", e, 0.5) == pytest.approx(
        0.5, rel=5e-3)


@pytest.mark.engine
def test_elastic_hooke_contact_time_is_pi_sqrt_m_over_k(engine, tmp_path):
    k = 2.0e5
    traj, _ = run(engine, wall_impact(model="hooke", k_n=k), tmp_path, "hooke_wall_elastic")
    p = traj.sphere(1)
    t0, t1, _, _ = contact_phase(p["t_s"].to_numpy(), R - p["z_m"].to_numpy())
    tc = math.pi * math.sqrt(MASS / k)
    assert measured("hooke wall t_c (e=1)", t1 - t0, tc) == pytest.approx(tc, rel=1e-2)


def incline(mu: float, theta_deg: float = 30.0, duration=0.1):
    """A sphere at rest at its static overlap on a flat wall, gravity tilted by theta."""
    g, th = 9.81, math.radians(theta_deg)
    gravity = (g * math.sin(th), 0.0, -g * math.cos(th))
    e_star = effective_modulus(E, NU, RIGID.youngs_modulus_Pa, RIGID.poisson_ratio)
    delta0 = hertz_static_overlap(MASS * g * math.cos(th), e_star, R)
    s_n = 2 * e_star * math.sqrt(R * delta0)
    dt = 2 * math.pi * math.sqrt(MASS / s_n) / 100
    return Scenario(
        name="incline", spheres=(sphere(1, (0.0, 0.0, R - delta0)),), materials=(GLASS, RIGID),
        walls=(FLOOR,), gravity_m_s2=gravity, contact=ContactLaw(restitution=0.5, friction=mu),
        dt_s=dt, duration_s=duration, output_every=20, max_overlap_m=delta0)


def fitted_acceleration(traj, start=0.02):
    p = traj.sphere(1)
    sel = p["t_s"] >= start
    return (np.polyfit(p["t_s"][sel], p["vx_m_s"][sel], 1)[0],
            np.polyfit(p["t_s"][sel], p["wy_rad_s"][sel], 1)[0])


@pytest.mark.engine
def test_sphere_on_incline_rolls_at_five_sevenths_g_sin_theta(engine, tmp_path):
    traj, _ = run(engine, incline(mu=0.5), tmp_path, "incline_roll")
    a, alpha = fitted_acceleration(traj)
    ref = 5 / 7 * 9.81 * 0.5
    assert measured("incline roll a (mu=0.5)", a, ref) == pytest.approx(ref, rel=5e-3)
    assert alpha * R == pytest.approx(a, rel=5e-3)            # no slip


@pytest.mark.engine
def test_sphere_on_steep_incline_slides_at_g_sin_minus_mu_cos(engine, tmp_path):
    traj, _ = run(engine, incline(mu=0.1), tmp_path, "incline_slide")
    a, alpha = fitted_acceleration(traj)
    th = math.radians(30.0)
    ref = 9.81 * (math.sin(th) - 0.1 * math.cos(th))
    assert measured("incline slide a (mu=0.1)", a, ref) == pytest.approx(ref, rel=5e-3)
    ref_alpha = 2.5 * 0.1 * 9.81 * math.cos(th) / R
    assert measured("incline slide alpha", alpha, ref_alpha) == pytest.approx(ref_alpha, rel=5e-3)


@pytest.mark.engine
def test_resting_sphere_reports_the_contact_force_m_g_not_gravity(engine, tmp_path):
    sc = incline(mu=0.5, theta_deg=0.0, duration=0.01)
    traj, _ = run(engine, sc, tmp_path, "resting")
    p = traj.sphere(1)
    measured("resting sphere f_z (worst row)", p["fz_N"].iloc[(p["fz_N"] - MASS * 9.81).abs()
             .argmax()], MASS * 9.81)
    np.testing.assert_allclose(p["fz_N"], MASS * 9.81, rtol=1e-7)
    np.testing.assert_allclose(p["vz_m_s"], 0.0, atol=1e-12)
    e = traj.energy
    stored = e[["kinetic_J", "rotational_J", "potential_J", "elastic_J"]].sum(axis=1)
    assert np.isfinite(stored).all() and e["dissipated_J"].isna().all()
    assert e["elastic_J"].iloc[0] > 0 and abs(stored - stored.iloc[0]).max() < 1e-9


@pytest.mark.engine
def test_ramped_load_acts_at_the_right_time_and_is_not_in_the_force(engine, tmp_path):
    """Free sphere, F(t) = c t along x from t = 0: v(t) = c t^2 / (2m) exactly (the trapezoid
    of a linear acceleration); a force one step late would be off by c t dt / m."""
    c, dt = 3.0, 1e-4
    load = Load(1, (1.0, 0.0, 0.0), (0.0, 1.0), (0.0, c))
    sc = Scenario(name="load", spheres=(sphere(1, (0.0, 0.0, 0.0)),), materials=(GLASS,),
                  contact=ContactLaw(), dt_s=dt, duration_s=0.05, output_every=10, loads=(load,))
    traj, _ = run(engine, sc, tmp_path, "ramp_load")
    p = traj.sphere(1)
    t = p["t_s"].to_numpy()
    np.testing.assert_allclose(p["vx_m_s"], c * t**2 / (2 * MASS), rtol=1e-9, atol=1e-12)
    x_exact = c * t**3 / (6 * MASS)
    assert np.max(np.abs(p["x_m"] - x_exact)) < 1e-3 * x_exact[-1]
    assert (p[["fx_N", "fy_N", "fz_N"]].abs().to_numpy() == 0.0).all()
    e = traj.energy
    ke = e["kinetic_J"].iloc[-1]
    stored = e[["kinetic_J", "rotational_J", "potential_J", "elastic_J"]].sum(axis=1)
    balance = stored - stored.iloc[0] - e["external_work_J"]
    assert balance.abs().max() < 1e-3 * ke      # load work balances kinetic energy


@pytest.mark.engine
def test_initial_velocity_is_v0_at_t0_and_constant_in_free_flight(engine, tmp_path):
    sc = Scenario(name="free", spheres=(sphere(1, (0, 0, 0), vel=(0.3, -0.2, 0.1),
                                               omega=(1.0, 2.0, 3.0)),),
                  materials=(GLASS,), contact=ContactLaw(), gravity_m_s2=(0.0, 0.0, -9.81),
                  dt_s=1e-4, duration_s=0.01, output_every=5)
    traj, workdir = run(engine, sc, tmp_path, "free_flight")
    p = traj.sphere(1)
    t = p["t_s"].to_numpy()
    np.testing.assert_allclose(p["vz_m_s"], 0.1 - 9.81 * t, atol=1e-12)
    np.testing.assert_allclose(p["z_m"], 0.1 * t - 0.5 * 9.81 * t**2, atol=1e-12)
    np.testing.assert_allclose(p["wy_rad_s"], 2.0, rtol=1e-14)
    assert p["vx_m_s"].iloc[0] == 0.3 and t[0] == 0.0 and len(t) == 21
    # the driver's timing marks (what `workbench bench` reads), and a self-contained run dir
    wall, how = engine.stepping_time(workdir)
    assert wall is not None and 0.0 < wall < 60.0, how
    assert not (workdir / "__pycache__").exists()


@pytest.mark.engine
def test_local_damping_is_cundalls_non_viscous_damping_of_the_total_force(engine, tmp_path):
    """A falling sphere under Cundall local damping alpha accelerates at (1 - alpha) g."""
    alpha = 0.3
    sc = Scenario(name="damped_fall", spheres=(sphere(1, (0, 0, 0)),), materials=(GLASS,),
                  contact=ContactLaw(), gravity_m_s2=(0.0, 0.0, -9.81), local_damping=alpha,
                  dt_s=1e-4, duration_s=0.02, output_every=10)
    traj, _ = run(engine, sc, tmp_path, "local_damping")
    p = traj.sphere(1)
    slope = np.polyfit(p["t_s"][2:], p["vz_m_s"][2:], 1)[0]
    assert measured("local damping fall acceleration", slope, -(1 - alpha) * 9.81) == \
        pytest.approx(-(1 - alpha) * 9.81, rel=1e-9)
    assert engine.native_parameters(sc)["NewtonIntegrator.damping"] == alpha


@pytest.mark.engine
def test_fixed_sphere_stays_put_and_reports_the_contact_force(engine, tmp_path):
    v = 0.5
    th = hertz_impact(effective_modulus(E, NU, E, NU), R / 2, MASS, v)  # m* = m: fixed = rigid
    sc = Scenario(name="fixed", spheres=(sphere(1, (0.0, 0.0, 0.0), fixed=True),
                                         sphere(2, (0.0, 0.0, 2 * R + 1e-7), (0.0, 0.0, -v))),
                  materials=(GLASS,), contact=ContactLaw(), dt_s=th.contact_time_s / 200,
                  duration_s=1.3 * th.contact_time_s, output_every=1)
    traj, _ = run(engine, sc, tmp_path, "fixed_sphere")
    a, b = traj.sphere(1), traj.sphere(2)
    assert (a[["x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s"]].to_numpy() == 0).all()
    assert a["fz_N"].min() == pytest.approx(-th.max_normal_force_N, rel=5e-3)
    assert b["fz_N"].max() == pytest.approx(th.max_normal_force_N, rel=5e-3)


# --- bonds ----------------------------------------------------------------------------------

BOND_E, BOND_NU = 1.0e8, 0.25


def bonded_chain(n_spheres=6, load_mode="cantilever", tip_load=0.2, rate=None, duration=None,
                 radius=0.01, radius_ratio=1.0, sigma=1e5, tau=1e12, dt=2e-5,
                 damping_coefficient=0.7, every=50):
    """A straight chain along x, root sphere fixed, tip load transverse (z) or axial (x)."""
    mat = Material("bond_spheres", 1e8, 0.25)
    spheres = tuple(Sphere(k + 1, (2 * radius * k, 0.0, 0.0), radius, RHO, mat.name,
                           fixed=(k == 0)) for k in range(n_spheres))
    bonds = tuple(Bond(k + 1, k + 2) for k in range(n_spheres - 1))
    direction = (0.0, 0.0, 1.0) if load_mode == "cantilever" else (1.0, 0.0, 0.0)
    if rate is None:
        times, forces = (0.0, 0.05, 1.0), (0.0, tip_load, tip_load)
    else:
        times, forces = (0.0, 1.0), (0.0, rate)
    duration = duration or 0.15
    return Scenario(
        name="chain", spheres=spheres, materials=(mat,), contact=ContactLaw(),
        bonds=bonds, bond_material=BondMaterial(BOND_E, BOND_NU, sigma, tau, radius_ratio),
        loads=(Load(n_spheres, direction, times, forces),), local_damping=damping_coefficient,
        dt_s=dt, duration_s=duration, output_every=every)


@pytest.mark.engine
@pytest.mark.parametrize("radius_ratio", [1.0, 0.5])
def test_cantilever_deflection_matches_the_exact_discrete_formula(engine, tmp_path, radius_ratio):
    n_spheres, p_load, radius = 6, 0.2, 0.01
    # The bending stiffness scales with radius_ratio^4: scale the load to keep the deflection,
    # and the time step and settling time with the slower vibration.
    slow = 1.0 / radius_ratio**2
    sc = bonded_chain(n_spheres, "cantilever", tip_load=p_load * radius_ratio**4,
                      radius_ratio=radius_ratio, dt=2e-5 * min(slow, 2.0),
                      duration=0.15 * slow)
    traj, _ = run(engine, sc, tmp_path, f"cantilever_{radius_ratio}")
    n, lb, rb = n_spheres - 1, 2 * radius, radius_ratio * radius
    area, inertia = math.pi * rb**2, math.pi * rb**4 / 4
    g_b = BOND_E / (2 * (1 + BOND_NU))
    load = p_load * radius_ratio**4
    exact = load * (n * lb) ** 3 / (3 * BOND_E * inertia) * (1 - 1 / (4 * n * n)) + \
        n * load / (g_b * area / lb)
    tip = traj.sphere(n_spheres)
    assert measured(f"cantilever tip deflection (R_b/R={radius_ratio})", tip["z_m"].iloc[-1],
                    exact) == pytest.approx(exact, rel=1e-2)
    assert traj.bonds["intact"].all()
    last = tip[tip["t_s"] > tip["t_s"].iloc[-1] - 0.02]
    assert np.ptp(last["z_m"]) < 2e-3 * exact                     # settled


@pytest.mark.engine
def test_bonded_chain_in_tension_breaks_at_sigma_c_times_area(engine, tmp_path):
    """docs/engines.md#bonded-chain-in-tension: 10 spheres, k_n = 1e5 N/m per bond, first break 10
    N."""
    radius, lb = 0.01, 0.02
    area = math.pi * radius**2
    bond_e = 1e5 * lb / area                 # k_n = E_b A / L_b = 1e5 N/m
    sigma = 10.0 / area                      # sigma_c A = 10 N
    sc = bonded_chain(10, "tension", rate=100.0, duration=0.12, sigma=sigma, dt=1e-5, every=10)
    sc = Scenario(**{**sc.__dict__, "bond_material": BondMaterial(bond_e, BOND_NU, sigma, 1e12)})
    traj, workdir = run(engine, sc, tmp_path, "chain_tension")
    back = engine.readback(workdir)["bond"]
    assert back["kn"] == pytest.approx(1e5, rel=1e-12)
    assert back["normalAdhesion"] == pytest.approx(10.0, rel=1e-12)
    bonds = traj.bonds
    broken = bonds[~bonds["intact"]]
    assert not broken.empty, "no bond broke"
    t_break = broken["t_s"].min()
    assert measured("chain tension break load", sc.loads[0].magnitude_N(t_break),
                    10.0) == pytest.approx(10.0, rel=2e-2)
    before = traj.contacts[traj.contacts["t_s"] < t_break]
    assert measured("chain largest bond force before break", (-before["fn_N"]).max(),
                    10.0) == pytest.approx(10.0, rel=2e-2)


@pytest.mark.engine
def test_bond_breaks_in_shear_at_tau_c_times_area_by_force_alone(engine, tmp_path):
    """Two bonded spheres, a transverse pull on the free one: the bond fails in shear at
    tau_c A (the force alone: YADE's criterion ignores the bending moment)."""
    radius = 0.01
    area = math.pi * radius**2
    sc = bonded_chain(2, "cantilever", rate=200.0, duration=0.05, sigma=1e12, tau=1e4,
                      dt=1e-5, every=5)
    traj, _ = run(engine, sc, tmp_path, "bond_shear")
    broken = traj.bonds[~traj.bonds["intact"]]
    assert not broken.empty
    t_break = broken["t_s"].min()
    assert measured("bond shear break load", sc.loads[0].magnitude_N(t_break),
                    1e4 * area) == pytest.approx(1e4 * area, rel=2e-2)


# --- sanity and process handling ------------------------------------------------------------

@pytest.mark.engine
def test_periodic_compression_reaches_the_target_and_love_weber_equals_the_cell(engine,
                                                                               tmp_path):
    """The acceptance on YADE, as own's (tests/cases/test_periodic_compression.py, 32 spheres, a
    few seconds): the target within 1 % for both stresses, the Love–Weber stress of the
    contacts table equal to YADE's getStress within 0.1 %, every theory check passing. Also:
    the cell table from t = 0 at every output time; the servo at the top rate from the first
    step (L(t_1)/L_0 = (1 − ε̇_max dt)^k within half a step's strain: one step more or less is
    a whole step's, and the gas barely touches before t_1); fluctuation velocities (a sphere
    that has touched nothing yet is at rest, where its total velocity is ε̇ x)."""
    r = periodic_compression_acceptance(engine, tmp_path)
    cell, p = r.traj.cell, r.traj.particles
    rate, dt, k = r.params["max_strain_rate_1_s"], r.scenario.dt_s, r.scenario.output_every
    ratio = cell["lx_m"].iloc[1] / cell["lx_m"].iloc[0]
    assert abs(ratio / (1.0 - rate * dt) ** k - 1.0) < 0.5 * rate * dt
    first = p[p["t_s"] == cell["t_s"].iloc[1]]
    speed = np.linalg.norm(first[["vx_m_s", "vy_m_s", "vz_m_s"]].to_numpy(), axis=1)
    assert (speed < 1e-12).sum() >= len(speed) // 2
    # a cell table without rows, or without a column, is a parse error naming the file
    path = tmp_path / "periodic-32" / yade_driver.CELL_FILE
    header, *_ = path.read_text().splitlines()
    for text in (header + "\n", header.rsplit(",", 1)[0] + "\n0,1,1,1,0,0\n"):
        path.write_text(text)
        with pytest.raises(ParseError, match=yade_driver.CELL_FILE):
            engine.read(tmp_path / "periodic-32")


@pytest.mark.engine
def test_a_forced_too_large_time_step_is_detected_as_unstable(engine, tmp_path):
    sc = wall_impact(v=1.0)
    big = wall_impact(v=1.0, dt=sc.dt_s * 400, force_dt=True)
    big = Scenario(**{**big.__dict__, "duration_s": 40 * big.dt_s})
    with pytest.raises(UnstableRun):
        run(engine, big, tmp_path, "unstable")


@pytest.mark.engine
def test_a_python_error_in_the_script_is_an_engine_error_with_the_traceback(engine, tmp_path):
    bundle = engine.render(wall_impact())
    driver = bundle.files[DRIVER_FILE]
    assert driver.count("self.O.run(self.n_steps + 1, True)") == 1
    broken = InputBundle("yade", {**bundle.files, DRIVER_FILE: driver.replace(
        "self.O.run(self.n_steps + 1, True)", "raise RuntimeError('boom')")}, "run.py")
    with pytest.raises(EngineRunError) as err:
        engine.run(broken, tmp_path / "boom")
    assert "boom" in str(err.value) and "exit=1" in str(err.value)


@pytest.mark.engine
def test_two_concurrent_runs_do_not_clash(engine, tmp_path):
    sc = wall_impact(restitution=0.5)
    results: dict[int, object] = {}

    def one(k):
        rec = engine.run(engine.render(sc), tmp_path / f"concurrent{k}")
        results[k] = check_trajectory(engine.read(rec.workdir), rec.workdir, sc, engine.name)

    t0 = time.perf_counter()
    threads = [threading.Thread(target=one, args=(k,)) for k in range(2)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    TIMINGS["two concurrent runs"] = time.perf_counter() - t0
    assert set(results) == {0, 1}
    a, b = results[0].particles, results[1].particles
    np.testing.assert_array_equal(a.to_numpy(), b.to_numpy())
