"""The ``settling`` case: parameters, geometry, time step, observables on hand-made beds, its
checks (no theory, engine comparisons with its own tolerances, no single-sphere curves), and a
real-engine cross-check of LIGGGHTS against LAMMPS at N = 343."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from comparisons.curves import curve_checks
from comparisons.pairwise import NO_THEORY_KIND, cross_engine_checks
from workbench import timestep
from workbench.cases import all_cases, get_case
from workbench.cases.settling import (
    coordination_number,
    crossing_time,
    lattice_size,
    settling_observables,
    volume_in_box,
)
from workbench.declarations import declarations
from workbench.engines import get_engine
from workbench.errors import InputError
from workbench.trajectory import Trajectory, mechanical_energy

CASE = get_case("settling")
R = 0.001


# --- registry, parameters, validation ------------------------------------------------------
def test_registered_after_the_four_design_cases():
    names = [c.name for c in all_cases()]
    assert names[:4] == ["elastic_impact", "restitution_drop", "friction_slope",
                         "bonded_beam_break"]
    assert names.index("settling") > 3


def test_defaults_are_the_documented_throughput_setup():
    p = CASE.resolve({})
    assert (p["n_particles"], p["radius_m"], p["density_kg_m3"], p["youngs_modulus_Pa"],
            p["poisson_ratio"], p["restitution"], p["friction"], p["normal_model"],
            p["lattice_spacing_m"]) == (1000, 0.001, 2500.0, 1e7, 0.3, 0.5, 0.5, "hertz",
                                        0.0022)
    sc = CASE.build(p)
    assert sc.dt_s == 1e-5
    assert len(sc.spheres) == 1000 and len(sc.walls) == 5
    assert sc.output_every == 1000 and 20 <= sc.n_steps // sc.output_every <= 40


@pytest.mark.parametrize("bad", ["0", "-8", "2.5", "abc", "1000001", "true"])
def test_bad_n_particles_is_refused_naming_it(bad):
    with pytest.raises(InputError) as info:
        CASE.resolve({"n_particles": bad})
    assert info.value.field == "n_particles"


def test_spacing_must_leave_a_gap_and_gravity_must_pull():
    with pytest.raises(InputError) as info:
        CASE.resolve({"lattice_spacing_m": "0.002"})
    assert info.value.field == "lattice_spacing_m"
    with pytest.raises(InputError) as info:
        CASE.resolve({"gravity_m_s2": "0"})
    assert info.value.field == "gravity_m_s2"


def test_a_time_step_above_the_critical_one_is_refused_naming_dt_s():
    with pytest.raises(InputError) as info:
        CASE.build({"dt_s": "1e-4"})
    assert info.value.field == "dt_s" and "dt_crit" in info.value.allowed


@pytest.mark.parametrize("n", [1, 7, 8, 9, 26, 27, 28, 999, 1000, 1001, 8000, 64000])
def test_lattice_is_the_smallest_cube_holding_n(n):
    k = lattice_size(n)
    assert k ** 3 >= n and (k - 1) ** 3 < n


@pytest.mark.parametrize("n", [27, 100, 343])
def test_spheres_fill_the_lattice_bottom_up_inside_the_box_without_touching(n):
    p = CASE.resolve({"n_particles": n, "seed": 7})
    sc = CASE.build(p)
    pos = np.array([s.position_m for s in sc.spheres])
    k, n_z = CASE.layers(p)
    width = CASE.box_width(p)
    assert len(pos) == n and width == pytest.approx(k * 0.0022)
    assert n_z == -(-n // k**2)
    assert (pos[:, :2] - R > 0).all() and (pos[:, :2] + R < width).all() and (pos[:, 2] > R).all()
    assert pos[:, 2].max() < n_z * 0.0022
    d = np.linalg.norm(pos[:, None] - pos[None, :], axis=2) + np.eye(n)
    assert d.min() > 2 * R
    # walls: the floor and four side walls, all on the spheres' side
    for w in sc.walls:
        gap = (pos - np.array(w.point_m)) @ np.array(w.normal)
        assert (gap > R).all()


def test_seed_changes_the_jitter_and_only_the_jitter():
    a = CASE.positions(CASE.resolve({"n_particles": 27, "seed": 1}))
    b = CASE.positions(CASE.resolve({"n_particles": 27, "seed": 2}))
    again = CASE.positions(CASE.resolve({"n_particles": 27, "seed": 1}))
    assert np.array_equal(a, again) and not np.allclose(a, b)
    assert np.abs(a - b).max() <= 2 * 0.9 * (0.0022 - 2 * R) / 2


def test_default_dt_is_1e_5_within_the_critical_step_of_eight_contacts_per_sphere():
    overlaps = []
    for n in (1000, 8000, 64000):
        p = CASE.resolve({"n_particles": n})
        sc = CASE.build(p)
        est = timestep.critical_time_step(sc)
        assert sc.max_contacts == 8 and est.detail["max_contacts"] == 8
        assert est.detail["walls_touched"] == 3  # floor and one of each pair of side walls
        assert sc.dt_s == pytest.approx(min(1e-5, 0.9 * est.dt_crit_s), rel=1e-15)
        assert sc.dt_s == 1e-5 or n > 1000
        overlaps.append(sc.max_overlap_m)
    # above the largest static overlap measured at N = 1000 (8.3 um), growing with the column
    # height as (n_z)^(2/3)
    assert overlaps[0] > 8.3e-6
    assert overlaps[1] / overlaps[0] == pytest.approx(2 ** (2 / 3))
    assert overlaps[2] / overlaps[1] == pytest.approx(2 ** (2 / 3))


def test_bench_scenario_runs_exactly_the_steps_with_two_frames():
    sc = CASE.bench_scenario(27, 200)
    assert sc.n_steps == 200 and sc.output_every == 200 and sc.dt_s == 1e-5
    assert len(sc.spheres) == 27
    with pytest.raises(InputError) as info:
        CASE.bench_scenario(0, 200)
    assert info.value.field == "n_particles"


# --- observables on hand-made beds ---------------------------------------------------------
def test_coordination_counts_overlapping_pairs_only():
    pos = np.array([[0, 0, 0], [1.999e-3, 0, 0], [0, 2.001e-3, 0], [10e-3, 0, 0]], float)
    assert coordination_number(pos, np.full(4, R)) == pytest.approx(2 * 1 / 4)
    # a simple cubic lattice squeezed by 0.1 %: 6 neighbours inside, fewer on the faces
    g = np.arange(5) * 1.998e-3
    lat = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    bonds = 3 * 5 * 5 * 4
    assert coordination_number(lat, np.full(len(lat), R)) == pytest.approx(2 * bonds / 125)


def test_volume_in_box_of_whole_and_cut_spheres():
    v = 4 / 3 * math.pi * R**3
    lo, hi = np.zeros(3), np.full(3, 0.01)
    inside = np.array([[0.005, 0.005, 0.005]])
    assert volume_in_box(inside, np.array([R]), lo, hi) == pytest.approx(v)
    half = np.array([[0.005, 0.005, 0.0]])       # cut by one face: half a sphere
    assert volume_in_box(half, np.array([R]), lo, hi) == pytest.approx(v / 2, rel=0.01)
    corner = np.array([[0.0, 0.0, 0.0]])         # an octant
    assert volume_in_box(corner, np.array([R]), lo, hi) == pytest.approx(v / 8, rel=0.02)
    assert volume_in_box(np.array([[0.02, 0.005, 0.005]]), np.array([R]), lo, hi) == 0.0


def test_crossing_time_interpolates_the_log_of_the_ratio():
    t = np.array([0.0, 0.01, 0.02, 0.03])
    ratio = np.array([0.0, 0.1, 0.001, 1e-4])
    assert crossing_time(t, ratio, 0.01) == pytest.approx(0.015)
    assert math.isnan(crossing_time(t, np.array([0.0, 0.1, 0.1, 0.1]), 0.01))  # never falls
    assert math.isnan(crossing_time(t, np.array([0.0, 1e-3, 1e-4, 1e-5]), 0.01))  # never rose
    # a second rise later does not matter: the first fall after the peak counts
    assert crossing_time(t, np.array([0.0, 0.1, 0.001, 0.05]), 0.01) == pytest.approx(0.015)


def _bed_trajectory(scenario, z_scale):
    """Two frames: the lattice at t = 0, and at the end the same lattice compressed vertically
    onto the floor (x, y unchanged) and at rest but for one slow sphere."""
    pos0 = np.array([s.position_m for s in scenario.spheres])
    end = pos0.copy()
    end[:, 2] = R + (pos0[:, 2] - pos0[:, 2].min()) * z_scale
    frames = []
    for t, pos, v in ((0.0, pos0, 0.0), (scenario.duration_s, end, 1e-3)):
        df = pd.DataFrame({"t_s": t, "id": [s.id for s in scenario.spheres],
                           "x_m": pos[:, 0], "y_m": pos[:, 1], "z_m": pos[:, 2]})
        for c in ("vx_m_s", "vy_m_s", "wx_rad_s", "wy_rad_s", "wz_rad_s", "fx_N", "fy_N",
                  "fz_N"):
            df[c] = 0.0
        df["vz_m_s"] = 0.0
        df.loc[0, "vz_m_s"] = v
        frames.append(df)
    particles = pd.concat(frames, ignore_index=True)
    return Trajectory(particles=particles, energy=mechanical_energy(particles, scenario))


def test_observables_of_a_compressed_lattice():
    p = CASE.resolve({"n_particles": 512, "jitter": 0.0})
    sc = CASE.build(p)
    a = 0.0022
    # z spacing 2.001 R (columns just apart), 8 layers: tops at R + 7*2.001R + R
    traj = _bed_trajectory(sc, 2.001 * R / a)
    o = settling_observables(traj, sc, CASE.box_width(p))
    assert o["bed_height_m"] == pytest.approx(2 * R + 7 * 2.001 * R)
    assert o["mean_height_m"] == pytest.approx(R + 3.5 * 2.001 * R)
    assert o["coordination_number"] == 0.0
    # squeezed: every vertical neighbour pair overlaps (7 per column, 64 columns)
    traj = _bed_trajectory(sc, 1.999 * R / a)
    o = settling_observables(traj, sc, CASE.box_width(p))
    assert o["coordination_number"] == pytest.approx(2 * 7 * 64 / 512)
    mass = sc.spheres[0].mass_kg
    released = mass * 9.81 * (np.array([s.position_m[2] for s in sc.spheres]).sum()
                              - traj.particles[traj.particles.t_s > 0].z_m.sum())
    assert o["kinetic_energy_ratio"] == pytest.approx(0.5 * mass * 1e-6 / released)
    assert math.isnan(o["settling_time_s"])  # never rose above 1 % of the energy released


def test_packing_fraction_counts_the_interior_box_only():
    # 6 x 6 columns at a 4 mm pitch, compressed to touching layers (centres R, 3R, ... 11R):
    # the box is x, y in [4, 20] mm (4 x 4 whole columns) and z in [4R, 12R - 4R]: exactly the
    # layers centred at 5R and 7R, 32 whole spheres in 16 x 16 x 4 mm^3.
    p = CASE.resolve({"n_particles": 216, "jitter": 0.0, "lattice_spacing_m": 0.004})
    sc = CASE.build(p)
    o = settling_observables(_bed_trajectory(sc, 2 * R / 0.004), sc, CASE.box_width(p))
    assert o["bed_height_m"] == pytest.approx(12 * R)
    expected = 32 * (4 / 3 * math.pi * R**3) / (0.016 * 0.016 * 0.004)
    assert o["packing_fraction"] == pytest.approx(expected, rel=1e-3)


# --- checks ----------------------------------------------------------------------------------
def _summary(values: dict[str, dict[str, float]]):
    runs, checks = [], []
    for engine, obs in values.items():
        runs.append({"case": "settling", "variant": "default", "engine": engine,
                     "status": "ok", "observables": obs, "run_dir": None})
        checks += [c.to_dict() for c in CASE.checks({}, obs, engine)]
    return {"runs": runs, "checks": checks}


GOOD = {"bed_height_m": 0.0164, "mean_height_m": 0.00828, "packing_fraction": 0.567,
        "coordination_number": 4.14, "settling_time_s": 0.074, "kinetic_energy_ratio": 1e-5}


def test_theory_rows_are_not_comparable_except_packing_range_and_rest():
    rows = {(c.observable, c.reference_kind): c for c in CASE.checks({}, GOOD, "lammps")}
    for name in ("bed_height_m", "mean_height_m", "packing_fraction", "coordination_number",
                 "settling_time_s"):
        row = rows[(name, NO_THEORY_KIND)]
        assert row.verdict == "not-comparable" and "no closed form" in row.reason
        assert row.tolerance == CASE.tolerances[name].value
    assert rows[("packing_fraction", "theory:random-packing")].verdict == "pass"
    assert rows[("kinetic_energy_ratio", "theory")].verdict == "pass"
    loose = CASE.checks({}, {**GOOD, "packing_fraction": 0.50, "kinetic_energy_ratio": 0.01},
                        "lammps")
    verdicts = {(c.observable, c.reference_kind): c.verdict for c in loose}
    # the random-packing range is informative: outside it is not a failure, it says so
    loose_row = next(c for c in loose if c.reference_kind == "theory:random-packing")
    assert loose_row.verdict == "not-comparable" and "informative" in loose_row.reason
    assert verdicts[("kinetic_energy_ratio", "theory")] == "fail"


def test_engines_are_compared_with_the_case_tolerances_despite_no_theory():
    close = {k: v * (1 + 0.8 * CASE.tolerances[k].value) if k != "kinetic_energy_ratio"
             else v for k, v in GOOD.items()}
    far = {**GOOD, "bed_height_m": GOOD["bed_height_m"] * 1.04}
    rows = cross_engine_checks(_summary({"liggghts": GOOD, "lammps": close, "yade": far}))
    by = {(r["engine"], r["observable"], r["reference_kind"]): r for r in rows}
    for name in GOOD:
        r = by[("lammps", name, "engine:liggghts")]
        assert r["verdict"] == "pass", r
        assert (r["tolerance"], r["tolerance_kind"]) == (CASE.tolerances[name].value,
                                                         CASE.tolerances[name].kind)
    bad = by[("yade", "bed_height_m", "engine:liggghts")]
    assert bad["verdict"] == "fail" and "0.025" in bad["reason"]


def test_single_sphere_curves_are_not_compared(tmp_path):
    sc = CASE.build({"n_particles": 27})
    runs = []
    for engine, scale in (("liggghts", 1.0), ("lammps", 1.3)):
        run_dir = tmp_path / engine
        run_dir.mkdir()
        (run_dir / "scenario.json").write_text(json.dumps(sc.to_dict()))
        _bed_trajectory(sc, scale * 2 * R / 0.0022).write(run_dir)
        runs.append({"case": "settling", "variant": "default", "engine": engine,
                     "status": "ok", "observables": {}, "run_dir": str(run_dir),
                     "params": {"n_particles": 27}})
    cases = declarations(runs, {("settling", "default"): sc})
    rows = curve_checks({"runs": runs, "checks": [], "cases": cases}, tmp_path)
    assert rows
    assert all(r["verdict"] == "not-comparable" and "chaotic" in r["reason"] for r in rows)


# --- real engines ----------------------------------------------------------------------------
def _run(engine_name, params, tmp_path):
    engine = get_engine(engine_name)
    assert engine.available(), engine.availability().reason
    p = CASE.resolve(params)
    sc = CASE.build(p)
    workdir = tmp_path / engine_name
    engine.run(engine.render(sc), workdir)
    return CASE.observe(engine.read(workdir), sc, p)


@pytest.mark.engine
@pytest.mark.slow
def test_liggghts_and_lammps_beds_agree_within_the_tolerances(tmp_path):
    params = {"n_particles": 343, "duration_s": 0.2}
    a = _run("liggghts", params, tmp_path)
    b = _run("lammps", params, tmp_path)
    for name in ("bed_height_m", "mean_height_m", "coordination_number"):
        assert abs(a[name] - b[name]) <= CASE.tolerances[name].value * abs(b[name]), (name, a, b)
    # a settled bed, not a lattice: 7 layers of 2.2 mm compact to ~12 mm, Z ~ 4, at rest
    for o in (a, b):
        assert 0.010 < o["bed_height_m"] < 0.0135
        assert 3.0 < o["coordination_number"] < 5.0
        assert o["kinetic_energy_ratio"] < 1e-3
