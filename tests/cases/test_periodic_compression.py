"""The ``periodic_compression`` case: its scenario contract (the periodic cell, its canonical
form, every engine rendering it and an adapter that does not opt in refused), the random gas,
bad input, its observables on a hand-made periodic lattice whose stress is known, its
references and checks, and a real run on own (the servo reaches the target within 1 % and the
Love–Weber stress equals the cell's)."""

from __future__ import annotations

import dataclasses
import itertools
import json
import math

import numpy as np
import pandas as pd
import pytest
from case_runs import periodic_compression_acceptance

from workbench.cases import all_cases, get_case
from workbench.cases.periodic_compression import (
    cell_length,
    compression_observables,
    mean_contact_force,
    random_gas,
)
from workbench.engines import ENGINE_NAMES, get_engine
from workbench.engines.sanity import cell_too_small
from workbench.errors import InputError
from workbench.scenario import PeriodicCell, Scenario, Sphere
from workbench.trajectory import Trajectory

CASE = get_case("periodic_compression")
R = 0.001


# --- the scenario contract ---------------------------------------------------------------------
def test_registered_and_builds_a_periodic_scenario_without_walls():
    assert "periodic_compression" in [c.name for c in all_cases()]
    p = CASE.resolve({})
    sc = CASE.build(p)
    cell = sc.periodic
    assert isinstance(cell, PeriodicCell) and not sc.walls and sc.gravity_m_s2 == (0, 0, 0)
    assert cell.lengths_m == (cell_length(128, R, 0.3),) * 3
    assert (cell.target_mean_stress_Pa, cell.servo_gain_1_s, cell.max_strain_rate_1_s) == (
        1e4, 10.0, 10.0)
    solid = len(sc.spheres) * 4 / 3 * math.pi * R ** 3
    assert solid / cell.volume_m3 == pytest.approx(0.3)
    assert sc.local_damping == 0.0 and sc.dt_s < CASE.time_step(p)[1].dt_crit_s


def test_the_periodic_cell_survives_the_canonical_form_and_others_keep_theirs():
    sc = CASE.build({"n_particles": 40})
    assert Scenario.from_json(sc.canonical_json()) == sc
    assert json.loads(sc.canonical_json())["periodic"]["servo_gain_1_s"] == 10.0
    other = get_case("elastic_impact").build({})
    assert "periodic" not in json.loads(other.canonical_json())


@pytest.mark.parametrize("engine", ENGINE_NAMES)
def test_every_engine_renders_the_cell_and_an_adapter_that_does_not_says_so(engine):
    # all four adapters render the cell; one that did not opt in (periodic_cell) is refused
    # with the reason before it plans anything
    sc = CASE.build({"n_particles": 40})
    adapter = get_engine(engine)
    assert adapter.supports(sc).ok, adapter.supports(sc).reason
    opted_out = type("NoCell", (type(adapter),), {"periodic_cell": False})(adapter.profile)
    support = opted_out.supports(sc)
    assert not support.ok and "periodic cell" in support.reason


def test_own_renders_the_cell_into_its_model():
    own = get_engine("own")
    sc = CASE.build({"n_particles": 40})
    assert own.supports(sc).ok
    model = json.loads(own.render(sc).files["model.json"])
    assert model["periodic"]["lengths_m"] == list(sc.periodic.lengths_m)
    assert model["periodic"]["servo"] == {"target_mean_stress_Pa": 1e4, "gain_1_s": 10.0,
                                          "max_strain_rate_1_s": 10.0}
    assert model["walls"] == [] and model["gravity_m_s2"] == [0.0, 0.0, 0.0]


@pytest.mark.parametrize("field, value", [("walls", "wall"), ("gravity_m_s2", "gravity"),
                                          ("position", "outside")])
def test_a_scenario_cell_refuses_walls_gravity_and_centres_outside(field, value):
    sc = CASE.build({"n_particles": 40})
    data = sc.to_dict()
    if value == "wall":
        data["walls"] = [{"id": -1, "point_m": [0, 0, 0], "normal": [0, 0, 1],
                          "material": "wall"}]
    elif value == "gravity":
        data["gravity_m_s2"] = [0.0, 0.0, -9.81]
    else:
        data["spheres"][0]["position_m"] = [sc.periodic.lengths_m[0], 0.0, 0.0]
        field = "sphere 1: position_m"
    with pytest.raises(InputError) as info:
        Scenario.from_dict(data)
    assert info.value.field == field


# --- the random gas -------------------------------------------------------------------------
def test_the_gas_is_reproducible_and_no_two_spheres_touch_through_any_image():
    length = cell_length(100, R, 0.33)
    a, b = random_gas(100, R, length, 5), random_gas(100, R, length, 5)
    assert np.array_equal(a, b) and not np.array_equal(a, random_gas(100, R, length, 6))
    assert np.all((a >= 0) & (a < length))
    upper = np.triu(np.ones((100, 100), dtype=bool), 1)
    closest = min(np.linalg.norm(a[None] + np.array(n) * length - a[:, None], axis=2)[upper].min()
                  for n in itertools.product((-1, 0, 1), repeat=3))
    assert closest > 2 * R


@pytest.mark.parametrize("overrides, field", [
    ({"gravity_m_s2": "9.81"}, "gravity_m_s2"),
    ({"target_mean_stress_Pa": "1e7"}, "target_mean_stress_Pa"),  # overlaps beyond 5 % of R
    ({"initial_packing_fraction": "0.4"}, "initial_packing_fraction"),
    ({"n_particles": "8"}, "n_particles"),
    ({"servo_gain_1_s": "0"}, "servo_gain_1_s"),
])
def test_bad_input_is_refused_naming_the_parameter(overrides, field):
    with pytest.raises(InputError) as info:
        CASE.build(overrides)
    assert info.value.field == field


# --- observables on a hand-made periodic lattice -----------------------------------------------
def lattice_trajectory(n=4, overlap=2e-6, force=0.02, wrapped=True):
    """A simple cubic lattice of n³ spheres in a periodic cell of n spacings a = 2R − δ, every
    sphere touching its six neighbours (the pairs across the faces included) with the normal
    force f; its cell table carries the stress f/a² (Love–Weber: p = N f a / V)."""
    a = 2 * R - overlap
    length = n * a
    ids = np.arange(1, n ** 3 + 1)
    grid = np.array(list(itertools.product(range(n), repeat=3)), dtype=float)
    centres = (grid + 0.5) * a
    if not wrapped:  # some engines keep unwrapped centres: shift a few by whole cells
        centres[::5] += length * np.array([1.0, -2.0, 0.0])
    index = {tuple(g): k for k, g in enumerate(grid.astype(int))}
    rows = []
    for g, k in index.items():
        for axis in range(3):
            nb = list(g)
            nb[axis] = (nb[axis] + 1) % n
            rows.append((ids[k], ids[index[tuple(nb)]]))
    t = 0.5
    particles = pd.DataFrame({"t_s": t, "id": ids, "x_m": centres[:, 0], "y_m": centres[:, 1],
                              "z_m": centres[:, 2], **{c: 0.0 for c in (
                                  "vx_m_s", "vy_m_s", "vz_m_s", "wx_rad_s", "wy_rad_s",
                                  "wz_rad_s", "fx_N", "fy_N", "fz_N")}})
    contacts = pd.DataFrame({"t_s": t, "i": [r[0] for r in rows], "j": [r[1] for r in rows],
                             "overlap_m": overlap, "fn_N": force, "ft_N": 0.0})
    stress = force / a ** 2
    cell = pd.DataFrame({"t_s": [0.0, t], "lx_m": [2 * length, length], "ly_m": [2 * length,
                         length], "lz_m": [2 * length, length], "sxx_Pa": [0.0, stress],
                         "syy_Pa": [0.0, stress], "szz_Pa": [0.0, stress]})
    traj = Trajectory(particles=particles, contacts=contacts, cell=cell)
    scenario = CASE.build({"n_particles": 40})
    spheres = tuple(Sphere(int(k), (0.0, 0.0, 0.0), R, 2500.0, "sphere") for k in ids)
    return traj, dataclasses.replace(scenario, spheres=spheres, periodic=None), stress, a


@pytest.mark.parametrize("wrapped", [True, False])
def test_observables_of_a_periodic_cubic_lattice(wrapped):
    traj, scenario, stress, a = lattice_trajectory(wrapped=wrapped)
    obs = compression_observables(traj, scenario)
    assert obs["mean_stress_Pa"] == pytest.approx(stress, rel=1e-12)
    assert obs["boundary_stress_Pa"] == pytest.approx(stress, rel=1e-12)
    assert obs["packing_fraction"] == pytest.approx(4 / 3 * math.pi * R ** 3 / a ** 3)
    assert obs["coordination_number"] == 6.0
    assert obs["fabric_anisotropy"] == pytest.approx(0.0, abs=1e-12)
    # the mean-contact-force relation (branches 2R), Z = 6, φ = (4/3 π R³)/a³, on the lattice
    # whose branches are a: its stress with 2R for a
    f = mean_contact_force(stress * 2 * R / a, R, 6.0, obs["packing_fraction"])
    assert f == pytest.approx(0.02, rel=1e-12)


def test_the_cell_table_is_stored_with_the_trajectory_and_only_when_it_has_rows(tmp_path):
    traj, _, _, _ = lattice_trajectory()
    traj.write(tmp_path / "periodic")
    loaded = Trajectory.load(tmp_path / "periodic")
    pd.testing.assert_frame_equal(loaded.cell, traj.cell)
    Trajectory(particles=traj.particles).write(tmp_path / "plain")
    assert not (tmp_path / "plain" / "cell.parquet").exists()
    assert Trajectory.load(tmp_path / "plain").cell.empty


def test_without_a_cell_table_nothing_is_measured():
    traj, scenario, _, _ = lattice_trajectory()
    bare = Trajectory(particles=traj.particles, contacts=traj.contacts)
    assert all(math.isnan(v) for v in compression_observables(bare, scenario).values())
    rows = CASE.checks({}, compression_observables(bare, scenario), "lammps")
    assert {r.verdict for r in rows} <= {"fail", "not-comparable"}
    assert any("cell table" in r.reason for r in rows if r.verdict == "fail")


def test_checks_judge_the_target_the_love_weber_identity_and_the_ranges():
    good = {"mean_stress_Pa": 1.0004e4, "boundary_stress_Pa": 1.0003e4,
            "packing_fraction": 0.60, "coordination_number": 4.9, "fabric_anisotropy": 0.03}
    rows = {(r.observable, r.reference_kind): r for r in CASE.checks({}, good, "own")}
    assert rows[("mean_stress_Pa", "theory")].verdict == "pass"
    assert rows[("mean_stress_Pa", "theory:love-weber")].verdict == "pass"
    assert rows[("mean_stress_Pa", "theory:love-weber")].reference == 1.0003e4
    assert rows[("packing_fraction", "theory:none")].verdict == "not-comparable"
    assert rows[("packing_fraction", "theory:random-packing")].verdict == "pass"
    assert rows[("coordination_number", "theory:isostatic")].verdict == "pass"
    assert rows[("fabric_anisotropy", "theory")].tolerance == pytest.approx(3 / math.sqrt(256))
    bad = {**good, "mean_stress_Pa": 1.03e4, "coordination_number": 6.5}
    rows = {(r.observable, r.reference_kind): r for r in CASE.checks({}, bad, "own")}
    assert rows[("mean_stress_Pa", "theory")].verdict == "fail"
    assert rows[("mean_stress_Pa", "theory:love-weber")].verdict == "fail"
    assert rows[("coordination_number", "theory:isostatic")].verdict == "not-comparable"


# --- a real run on own ------------------------------------------------------------------------
def test_own_compresses_to_the_target_within_1_percent_and_love_weber_equals_the_cell(tmp_path):
    """The acceptance on own, at 32 spheres (a few seconds; a small cell takes a servo twice
    as quick): every theory check of the case passes — the target within 1 % for both
    stresses, the Love–Weber identity within 0.1 %."""
    periodic_compression_acceptance(get_engine("own"), tmp_path)


def test_a_cell_shrunk_to_two_diameters_is_refused_by_the_sanity_stage():
    """Minimum image holds only while every length exceeds two sphere diameters (Scenario
    checks it at the start); a run whose cell table goes below it is unstable, whatever the
    engine did, and the reason names the length and the time."""
    traj, _, _, _ = lattice_trajectory()
    periodic = CASE.build({"n_particles": 40})
    spheres = tuple(Sphere(s.id, s.position_m, R, 2500.0, "sphere") for s in periodic.spheres)
    scenario = dataclasses.replace(periodic, spheres=spheres)
    assert cell_too_small(traj, scenario) == ""
    assert cell_too_small(traj, dataclasses.replace(scenario, periodic=None)) == ""
    shrunk = traj.cell.copy()
    shrunk.loc[1, ["lx_m", "ly_m", "lz_m"]] = (4 * R, 9 * R, 9 * R)
    reason = cell_too_small(Trajectory(particles=traj.particles, cell=shrunk), scenario)
    assert "minimum image" in reason and f"{4 * R:.6g} m" in reason and "t = 0.5 s" in reason
    shrunk.loc[1, "lx_m"] = 4 * R * (1 + 1e-12)
    assert cell_too_small(Trajectory(particles=traj.particles, cell=shrunk), scenario) == ""
