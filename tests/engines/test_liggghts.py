"""LIGGGHTS-PUBLIC 3.8 adapter: rendering, support decisions, native parameters, error paths,
and real-engine physics against closed forms (physics.md §1, §2, §4).

Real-engine tests are marked ``engine``; LIGGGHTS is installed here, so they must run, not skip.
Regenerate the golden inputs with ``WORKBENCH_REGEN_GOLDEN=1``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

import jinja2
import numpy as np
import pytest
from golden_compare import check_golden

from workbench import damping
from workbench.engines import get_engine
from workbench.engines.base import STDOUT_FILE, RunRecord
from workbench.engines.liggghts import (
    DUMP_FILE,
    FINAL_DUMP_FILE,
    RIGID_WALL_FACTOR,
    LiggghtsEngine,
    _environment,
    _load_expression,
    num,
    parse_dump,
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

GOLDEN = Path(__file__).parent / "golden" / "liggghts"
HERTZ_TC = 2.86827  # 2 (15/16)^(2/5) int_0^1 dx / sqrt(1 - x^(5/2))  (physics.md §1)

E, NU, R, RHO = 7.0e10, 0.28, 0.004, 2700.0
MASS = 4.0 / 3.0 * math.pi * R**3 * RHO
TIMINGS: dict[str, float] = {}


# --- scenario builders -----------------------------------------------------------------------
def materials(wall_E=math.inf, wall_nu=NU, sphere_E=E):
    return (Material("sphere", sphere_E, NU), Material("wall", wall_E, wall_nu))


def hertz_theory(e_star, r_star, m_star, v):
    """delta_max, F_max and t_c of an elastic Hertz impact at relative normal speed v."""
    d_max = (15.0 * m_star * v**2 / (16.0 * e_star * math.sqrt(r_star))) ** 0.4
    f_max = 4.0 / 3.0 * e_star * math.sqrt(r_star) * d_max**1.5
    t_c = HERTZ_TC * (m_star**2 / (r_star * e_star**2 * v)) ** 0.2
    return d_max, f_max, t_c


def wall_impact(contact=None, *, v=1.0, wall_E=math.inf, steps_per_tc=200, output_every=1,
                gravity=(0.0, 0.0, 0.0)):
    contact = contact or ContactLaw()
    e_star = 1.0 / ((1 - NU**2) / E + (0.0 if math.isinf(wall_E) else (1 - NU**2) / wall_E))
    if contact.normal_model == "hertz":
        t_c = hertz_theory(e_star, R, MASS, v)[2]
    else:
        t_c = math.pi * math.sqrt(MASS / contact.normal_stiffness_N_m)
    gap = 1e-3 * R
    dt = t_c / steps_per_tc
    sc = Scenario("wall_impact",
                  spheres=(Sphere(1, (0.0, 0.0, R + gap), R, RHO, "sphere",
                                  velocity_m_s=(0.0, 0.0, -v)),),
                  materials=materials(wall_E), contact=contact, dt_s=dt,
                  duration_s=1.6 * t_c + gap / v, output_every=output_every,
                  walls=(Wall(-1, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), "wall"),),
                  gravity_m_s2=gravity)
    return sc, e_star, t_c


def pair_impact(v=0.5, steps_per_tc=200):
    e_star = E / (2 * (1 - NU**2))
    t_c = hertz_theory(e_star, R / 2, MASS / 2, 2 * v)[2]
    gap = 1e-3 * R
    sc = Scenario("pair_impact",
                  spheres=(Sphere(1, (-R - gap, 0.0, 0.0), R, RHO, "sphere",
                                  velocity_m_s=(v, 0.0, 0.0)),
                           Sphere(2, (R + gap, 0.0, 0.0), R, RHO, "sphere",
                                  velocity_m_s=(-v, 0.0, 0.0))),
                  materials=materials(), contact=ContactLaw(), dt_s=t_c / steps_per_tc,
                  duration_s=1.6 * t_c + gap / v)
    return sc, e_star, t_c


def static_overlap(weight_N, e_star=E / (1 - NU**2), r_star=R):
    return (weight_N / (4.0 / 3.0 * e_star * math.sqrt(r_star))) ** (2.0 / 3.0)


def slope(theta_deg, friction, rolling_friction=0.0, g=9.81, duration=0.02):
    th = math.radians(theta_deg)
    gravity = (g * math.sin(th), 0.0, -g * math.cos(th))
    delta0 = static_overlap(MASS * g * math.cos(th))
    contact = ContactLaw(restitution=0.5, friction=friction, rolling_friction=rolling_friction)
    return Scenario("slope", spheres=(Sphere(1, (0.0, 0.0, R - delta0), R, RHO, "sphere"),),
                    materials=materials(), contact=contact, dt_s=1e-6, duration_s=duration,
                    output_every=100,
                    walls=(Wall(-1, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), "wall"),),
                    gravity_m_s2=gravity)


# --- measuring -------------------------------------------------------------------------------
def impact_observables(t, overlap, force, vn):
    """Contact time between the interpolated zero crossings of the overlap, its maximum, the
    maximum normal force and the rebound ratio (normal speeds at those crossings)."""
    inside = np.flatnonzero(overlap > 0)
    i0, i1 = inside[0], inside[-1]
    ta = t[i0 - 1] - overlap[i0 - 1] * (t[i0] - t[i0 - 1]) / (overlap[i0] - overlap[i0 - 1])
    tb = t[i1] - overlap[i1] * (t[i1 + 1] - t[i1]) / (overlap[i1 + 1] - overlap[i1])
    va = np.interp(ta, t[i0 - 1: i0 + 1], vn[i0 - 1: i0 + 1])
    vb = np.interp(tb, t[i1: i1 + 2], vn[i1: i1 + 2])
    return {"t_c": tb - ta, "d_max": overlap.max(), "f_max": force.max(), "e": -vb / va}


def run(engine, scenario, tmp_path, label):
    bundle = engine.render(scenario)
    t0 = time.perf_counter()
    engine.run(bundle, tmp_path / label)
    traj = engine.read(tmp_path / label)
    TIMINGS[label] = time.perf_counter() - t0
    print(f"[liggghts timing] {label}: {TIMINGS[label]:.3f} s")
    return traj


def wall_impact_result(engine, scenario, tmp_path, label):
    p = run(engine, scenario, tmp_path, label).sphere(1)
    return impact_observables(p["t_s"].to_numpy(), R - p["z_m"].to_numpy(),
                              p["fz_N"].to_numpy(), p["vz_m_s"].to_numpy())


def rel(value, reference):
    return value / reference - 1.0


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
    sc, _, _ = wall_impact()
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
    "hertz_rigid_wall_clamped": lambda: wall_impact(ContactLaw(restitution=0.5))[0],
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
}


@pytest.mark.parametrize("case", sorted(GOLDEN_CASES))
def test_rendered_inputs_match_the_golden_files(engine, case):
    bundle = engine.render(GOLDEN_CASES[case]())
    folder = GOLDEN / case
    for name in ("in.liggghts", "spheres.data"):
        check_golden(bundle.files[name], folder / name)


def test_a_load_is_the_scenario_magnitude_at_every_time():
    load = Load(1, (0.0, 0.0, 1.0), (1e-3, 2e-3, 5e-3), (0.5, 2.0, 1.0))
    expr = _load_expression(load)
    for t in np.linspace(0.0, 8e-3, 81):
        value = eval(expr.replace("v_t", repr(float(t))))  # our own formula, numbers only
        assert value == pytest.approx(load.magnitude_N(float(t)), rel=1e-12, abs=1e-12)


def test_rigid_wall_gets_a_wall_type_whose_mixing_is_exactly_rigid(engine):
    sc, e_star, _ = wall_impact()
    npar = engine.native_parameters(sc)
    assert npar["youngsModulus_wall"] == RIGID_WALL_FACTOR * E
    assert npar["Yeff_sphere_wall"] == E / (1 - NU**2)
    g = E / (2 * (1 + NU))
    assert npar["Geff_sphere_wall"] == pytest.approx(g / (2 - NU), rel=1e-15)
    assert npar["coefficientRestitution"] == 1.0 and npar["betaeff"] == 0.0
    assert npar["limitForce"] == "on"


def test_finite_wall_material_is_given_as_is_and_mixed_by_liggghts(engine):
    sc, e_star, _ = wall_impact(wall_E=2.1e11)
    npar = engine.native_parameters(sc)
    assert npar["youngsModulus_wall"] == 2.1e11
    assert npar["Yeff_sphere_wall"] == pytest.approx(e_star, rel=1e-15)


def test_hertz_restitution_handed_to_the_engine_follows_the_damping_law(engine):
    std = wall_impact(ContactLaw(restitution=0.35, damping_law="standard"))[0]
    assert engine.native_parameters(std)["coefficientRestitution"] == 0.35
    cc = wall_impact(ContactLaw(restitution=0.5))[0]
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
    sc = wall_impact(law)[0]
    npar = engine.native_parameters(sc)
    zeta = damping.zeta_clamp_corrected(0.5)
    assert npar["kn"] == k and npar["kt"] == k
    assert npar["gamman_sphere_wall"] == pytest.approx(2 * zeta * math.sqrt(k / MASS))
    assert npar["cn_sphere_wall"] == pytest.approx(2 * zeta * math.sqrt(k * MASS))
    assert npar["gamman_sphere_sphere"] == pytest.approx(2 * zeta * math.sqrt(2 * k / MASS))


def test_hooke_can_express_an_overdamped_clamped_contact(engine):
    law = ContactLaw(normal_model="hooke", normal_stiffness_N_m=1e5, restitution=0.1)
    assert engine.supports(wall_impact(law)[0])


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
    sc, _, _ = pair_impact()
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


def test_output_that_stops_before_the_last_step_is_an_unstable_run(engine, tmp_path):
    sc, _, _ = wall_impact()
    bundle = engine.render(sc)
    bundle.write(tmp_path)
    (tmp_path / DUMP_FILE).write_text(
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS mm mm mm\n"
        "0 1\n0 1\n0 1\nITEM: ATOMS id x y z vx vy vz omegax omegay omegaz "
        "f_contact_force[1] f_contact_force[2] f_contact_force[3]\n"
        "1 0 0 0.01 0 0 -1 0 0 0 0 0 0\n")
    with pytest.raises(UnstableRun, match="stopped early"):
        engine.read(tmp_path)


# ============================================================================================
# real engine
# ============================================================================================
@pytest.mark.engine
def test_the_installed_engine_reports_its_version(real_engine):
    assert real_engine.version().startswith("LIGGGHTS-PUBLIC 3.8")


@pytest.mark.engine
def test_hertz_sphere_on_rigid_wall_matches_hertz_theory(real_engine, tmp_path):
    sc, e_star, t_c = wall_impact()
    d_max, f_max, _ = hertz_theory(e_star, R, MASS, 1.0)
    obs = wall_impact_result(real_engine, sc, tmp_path, "hertz_wall")
    print(f"wall: t_c {rel(obs['t_c'], t_c):+.2e} d_max {rel(obs['d_max'], d_max):+.2e} "
          f"F_max {rel(obs['f_max'], f_max):+.2e} e {obs['e']:.7f}")
    assert abs(rel(obs["t_c"], t_c)) < 1e-4  # engines.md: 0.001 %
    assert abs(rel(obs["d_max"], d_max)) < 5e-3
    assert abs(rel(obs["f_max"], f_max)) < 5e-3
    assert obs["e"] == pytest.approx(1.0, abs=1e-4)


@pytest.mark.engine
def test_hertz_sphere_on_finite_wall_uses_the_mixed_modulus(real_engine, tmp_path):
    sc, e_star, t_c = wall_impact(wall_E=E)  # same-material wall: E* = E / (2(1-nu^2))
    d_max, f_max, _ = hertz_theory(e_star, R, MASS, 1.0)
    obs = wall_impact_result(real_engine, sc, tmp_path, "hertz_finite_wall")
    assert abs(rel(obs["t_c"], t_c)) < 1e-2
    assert abs(rel(obs["d_max"], d_max)) < 5e-3
    assert abs(rel(obs["f_max"], f_max)) < 5e-3


@pytest.mark.engine
def test_hertz_sphere_sphere_impact_matches_hertz_theory(real_engine, tmp_path):
    sc, e_star, t_c = pair_impact(v=0.5)
    d_max, f_max, _ = hertz_theory(e_star, R / 2, MASS / 2, 1.0)
    traj = run(real_engine, sc, tmp_path, "hertz_pair")
    a, b = traj.sphere(1), traj.sphere(2)
    overlap = 2 * R - (b["x_m"].to_numpy() - a["x_m"].to_numpy())
    vrel = b["vx_m_s"].to_numpy() - a["vx_m_s"].to_numpy()
    obs = impact_observables(a["t_s"].to_numpy(), overlap, -a["fx_N"].to_numpy(), vrel)
    print(f"pair: t_c {rel(obs['t_c'], t_c):+.2e} d_max {rel(obs['d_max'], d_max):+.2e} "
          f"F_max {rel(obs['f_max'], f_max):+.2e}")
    assert abs(rel(obs["t_c"], t_c)) < 1e-2
    assert abs(rel(obs["d_max"], d_max)) < 5e-3
    assert abs(rel(obs["f_max"], f_max)) < 5e-3
    assert obs["e"] == pytest.approx(1.0, abs=1e-4)
    # Newton's third law in the contact-only forces
    np.testing.assert_allclose(a["fx_N"], -b["fx_N"], atol=1e-9 * f_max)


@pytest.mark.engine
@pytest.mark.parametrize("e, law, tension", [
    (0.5, "clamp_corrected", False),
    (0.8, "clamp_corrected", False),
    (0.35, "standard", False),
    (0.35, "standard", True),
])
def test_hertz_restitution_at_zero_gravity(real_engine, tmp_path, e, law, tension):
    contact = ContactLaw(restitution=e, damping_law=law, tension_at_separation=tension)
    sc, _, _ = wall_impact(contact)
    expected = damping.expected_restitution(e, law, tension)
    obs = wall_impact_result(real_engine, sc, tmp_path, f"hertz_e{e}_{law}_{tension}")
    print(f"e={e} {law} tension={tension}: {obs['e']:.5f} vs {expected:.5f} "
          f"({rel(obs['e'], expected):+.2e})")
    assert abs(rel(obs["e"], expected)) < 5e-3


@pytest.mark.engine
def test_clamped_standard_matches_the_measured_reference_of_engines_md(real_engine, tmp_path):
    # engines.md §7: E = 70 GPa, R = 4 mm, e = 0.35, dt = t_c/200, clamped -> 0.4333
    sc, _, _ = wall_impact(ContactLaw(restitution=0.35, damping_law="standard"))
    obs = wall_impact_result(real_engine, sc, tmp_path, "engines_md_0.4333")
    assert obs["e"] == pytest.approx(0.4333, abs=1e-3)


@pytest.mark.engine
def test_hooke_elastic_contact_time_and_restitution(real_engine, tmp_path):
    k = 1e5
    sc, _, t_c = wall_impact(ContactLaw(normal_model="hooke", normal_stiffness_N_m=k))
    obs = wall_impact_result(real_engine, sc, tmp_path, "hooke_elastic")
    assert abs(rel(obs["t_c"], t_c)) < 1e-2
    d_max = 1.0 * math.sqrt(MASS / k)
    assert abs(rel(obs["d_max"], d_max)) < 5e-3
    assert abs(rel(obs["f_max"], k * d_max)) < 5e-3
    assert obs["e"] == pytest.approx(1.0, abs=1e-4)


@pytest.mark.engine
@pytest.mark.parametrize("e, law, tension", [
    (0.5, "clamp_corrected", False),
    (0.1, "clamp_corrected", False),  # overdamped: zeta* > 1
    (0.5, "standard", True),
])
def test_hooke_restitution_at_zero_gravity(real_engine, tmp_path, e, law, tension):
    contact = ContactLaw(normal_model="hooke", normal_stiffness_N_m=1e5, restitution=e,
                         damping_law=law, tension_at_separation=tension)
    # the overdamped contact needs a finer step: the explicit dashpot error is first order in
    # zeta omega_0 dt (e = 0.0986 at t_c/200, 0.0997 at t_c/1000, 0.09996 at t_c/4000)
    n = 1000 if e < 0.136 else 200
    sc, _, _ = wall_impact(contact, steps_per_tc=n, output_every=n // 200)
    obs = wall_impact_result(real_engine, sc, tmp_path, f"hooke_e{e}_{law}_{tension}")
    expected = damping.expected_restitution(e, law, tension)
    print(f"hooke e={e} {law}: {obs['e']:.5f} vs {expected:.5f}")
    assert abs(rel(obs["e"], expected)) < 5e-3


def along_slope_acceleration(traj, t0=0.005):
    p = traj.sphere(1)
    sel = p["t_s"] >= t0
    a = np.polyfit(p["t_s"][sel], p["vx_m_s"][sel], 1)[0]
    alpha = np.polyfit(p["t_s"][sel], p["wy_rad_s"][sel], 1)[0]
    return a, alpha, p


@pytest.mark.engine
def test_sphere_rolls_down_a_slope_at_five_sevenths_g_sin_theta(real_engine, tmp_path):
    th = math.radians(30)
    a, alpha, p = along_slope_acceleration(run(real_engine, slope(30, 0.5), tmp_path, "roll"))
    ref = 5 / 7 * 9.81 * math.sin(th)
    print(f"rolling: {a:.6f} vs {ref:.6f} ({rel(a, ref):+.2e})")
    assert abs(rel(a, ref)) < 5e-3
    assert abs(rel(alpha * R, ref)) < 5e-3  # rolling without slip
    assert abs(p["vx_m_s"].iloc[-1] - p["wy_rad_s"].iloc[-1] * R) < 1e-3


@pytest.mark.engine
def test_sphere_slides_down_a_steep_slope_at_g_sin_minus_mu_cos(real_engine, tmp_path):
    th = math.radians(30)
    a, alpha, _ = along_slope_acceleration(run(real_engine, slope(30, 0.1), tmp_path, "slide"))
    ref = 9.81 * (math.sin(th) - 0.1 * math.cos(th))
    print(f"sliding: {a:.6f} vs {ref:.6f} ({rel(a, ref):+.2e})")
    assert abs(rel(a, ref)) < 5e-3
    assert abs(rel(alpha, 5 * 0.1 * 9.81 * math.cos(th) / (2 * R))) < 5e-3


@pytest.mark.engine
def test_rolling_resistance_epsd2_slows_the_rolling_sphere(real_engine, tmp_path):
    th = math.radians(30)
    traj = run(real_engine, slope(30, 0.5, rolling_friction=0.1), tmp_path, "rolling_friction")
    a, _, _ = along_slope_acceleration(traj)
    ref = 5 / 7 * 9.81 * (math.sin(th) - 0.1 * math.cos(th))
    print(f"rolling resistance: {a:.6f} vs {ref:.6f} ({rel(a, ref):+.2e})")
    assert abs(rel(a, ref)) < 5e-3


@pytest.mark.engine
def test_resting_sphere_reports_the_contact_force_not_the_net_force(real_engine, tmp_path):
    g = 9.81
    delta0 = static_overlap(MASS * g)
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
    delta0 = static_overlap(MASS * g, e_star=E / (2 * (1 - NU**2)), r_star=R / 2)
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
    e_star, v, gap = E / (2 * (1 - NU**2)), 1.0, 1e-3 * R
    d_max, f_max, t_c = hertz_theory(e_star, R / 2, MASS, v)
    spheres = (Sphere(1, (0.0, 0.0, 0.0), R, RHO, "sphere", fixed=True),
               Sphere(2, (2 * R + gap, 0.0, 0.0), R, RHO, "sphere", velocity_m_s=(-v, 0.0, 0.0)))
    sc = Scenario("fixed_partner", spheres=spheres, materials=materials(), contact=ContactLaw(),
                  dt_s=t_c / 200, duration_s=1.6 * t_c + gap / v)
    traj = run(real_engine, sc, tmp_path, "fixed_partner")
    p = traj.sphere(2)
    obs = impact_observables(p["t_s"].to_numpy(), 2 * R - p["x_m"].to_numpy(),
                             p["fx_N"].to_numpy(), -p["vx_m_s"].to_numpy())
    assert abs(rel(obs["t_c"], t_c)) < 1e-2
    assert abs(rel(obs["d_max"], d_max)) < 5e-3
    assert abs(rel(obs["f_max"], f_max)) < 5e-3
    assert np.all(traj.sphere(1)["x_m"] == 0.0)
    assert traj.sphere(1)["fx_N"].min() == pytest.approx(-obs["f_max"])


@pytest.mark.engine
def test_output_has_step_zero_and_the_last_step_at_consistent_times(real_engine, tmp_path):
    sc, _, _ = wall_impact(output_every=7)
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


@pytest.mark.engine
def test_a_time_step_above_the_critical_one_is_caught_as_unstable(real_engine, tmp_path):
    sc, _, t_c = wall_impact(ContactLaw(restitution=0.5))
    sc = dataclasses.replace(sc, dt_s=0.9 * t_c, duration_s=20 * t_c, force_dt=True)
    bundle = real_engine.render(sc)
    with pytest.raises(UnstableRun) as info:
        real_engine.run(bundle, tmp_path / "unstable")
        real_engine.read(tmp_path / "unstable")
    assert info.value.status == "unstable"
    assert real_engine.loop_time_s(tmp_path / "unstable") > 0.0


@pytest.mark.engine
def test_a_missing_input_file_is_an_engine_error(real_engine, tmp_path):
    sc, _, _ = wall_impact()
    bundle = real_engine.render(sc)
    bundle = dataclasses.replace(bundle, entry="does-not-exist.in")
    with pytest.raises(EngineRunError, match="input file"):
        real_engine.run(bundle, tmp_path / "missing")


@pytest.mark.engine
def test_an_input_liggghts_refuses_is_an_engine_error_with_its_message(real_engine, tmp_path):
    sc, _, _ = wall_impact()
    bundle = real_engine.render(sc)
    files = dict(bundle.files)
    files["in.liggghts"] = files["in.liggghts"].replace("hard_particles  yes\n", "")
    bundle = dataclasses.replace(bundle, files=files)
    with pytest.raises(EngineRunError, match="youngsModulus"):
        real_engine.run(bundle, tmp_path / "refused")
