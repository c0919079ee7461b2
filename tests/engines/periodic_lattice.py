"""A periodic simple cubic lattice under the stress servo, shared by the LAMMPS-family engine
tests: every number of its run is a Hertz force of the box's side, so the cell table can be
checked row by row against the servo law (own_solver.periodic.servo_strain_rate)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from comparisons import homogenisation as hg
from own_solver.normal import hertz_force
from own_solver.periodic import servo_strain_rate
from workbench.scenario import ContactLaw, Material, PeriodicCell, Scenario, Sphere

#: The servo: p* = 1.25 p_0, so the box is squeezed at the largest rate for its first 55 steps
#: and in proportion to the error for the other 145.
TARGET, GAIN_1_S, MAX_RATE_1_S = 1.25, 50.0, 6.0
DT_S, STEPS = 1e-7, 200


def lattice_stress(length_m: float, radius_m: float, e_star: float, n: int = 3) -> float:
    """The mean stress of a simple cubic lattice of n³ spheres in a periodic box of side L,
    each touching its six neighbours at the spacing a = L/n: f(2R − a)/a² with the Hertz force
    of the pair's E* (Love–Weber: 3 n³ contacts of branch a over V = L³)."""
    a = length_m / n
    return float(hertz_force(e_star, radius_m / 2, 2 * radius_m - a)) / a ** 2


def periodic_lattice(material: Material, radius_m: float, density_kg_m3: float, e_star: float,
                     n: int = 3, overlap_ratio: float = 1e-3) -> Scenario:
    """n³ spheres at rest on a simple cubic lattice of spacing 2R − overlap filling a periodic
    box, every pair of neighbours (those across the faces included) in contact; the servo's
    target TARGET times the lattice's stress, output every step. By symmetry no sphere moves
    but with the box."""
    a = 2 * radius_m - overlap_ratio * radius_m
    spheres = tuple(Sphere(k + 1, tuple((c + 0.5) * a for c in cell), radius_m, density_kg_m3,
                           material.name)
                    for k, cell in enumerate(itertools.product(range(n), repeat=3)))
    cell = PeriodicCell((n * a,) * 3, TARGET * lattice_stress(n * a, radius_m, e_star, n),
                        GAIN_1_S, MAX_RATE_1_S)
    return Scenario(name="periodic_lattice", materials=(material,), spheres=spheres,
                    contact=ContactLaw(restitution=0.5, friction=0.3), dt_s=DT_S,
                    duration_s=STEPS * DT_S, output_every=1, periodic=cell)


def check_the_servo_law(traj, scenario: Scenario, e_star: float) -> None:
    """A LAMMPS-family cell-table row holds the box after that step's deformation and the
    pressure of that step's forces, computed in the box of the row before. So: the pressure is
    the lattice's Hertz stress of the previous row's box; each length grew by
    clip(g (p − p*)/p*, ±ε̇_max) dt of the row's own pressure, through the clipped start and the
    proportional approach; at t = 0 (nothing deformed yet) the Love–Weber stress of the
    contacts table, every pair across a face in it once with its image's branch, is the box's;
    the velocities (fluctuations under remap x) stay zero."""
    servo, radius = scenario.periodic, scenario.spheres[0].radius_m
    cell = traj.cell.sort_values("t_s")
    assert len(cell) == STEPS + 1 and (np.diff(cell["t_s"]) > 0).all()
    length = cell["lx_m"].to_numpy()
    assert (cell["ly_m"].to_numpy() == length).all() and (cell["lz_m"].to_numpy() == length).all()
    assert length[0] == servo.lengths_m[0]
    pressure = cell[["sxx_Pa", "syy_Pa", "szz_Pa"]].mean(axis=1).to_numpy()
    box_of_forces = np.concatenate([length[:1], length[:-1]])
    np.testing.assert_allclose(pressure, [lattice_stress(x, radius, e_star)
                                          for x in box_of_forces], rtol=1e-9)
    target = servo.target_mean_stress_Pa
    raw = servo.servo_gain_1_s * (pressure - target) / target
    rate = np.array([servo_strain_rate(p, target, servo.servo_gain_1_s,
                                       servo.max_strain_rate_1_s) for p in pressure])
    assert (np.abs(raw) > servo.max_strain_rate_1_s).sum() > 10  # clipped
    assert (np.abs(raw) < servo.max_strain_rate_1_s).sum() > 100  # proportional
    np.testing.assert_allclose(length[1:] / length[:-1] - 1.0, rate[1:] * scenario.dt_s,
                               rtol=1e-6)
    first = traj.particles[traj.particles["t_s"] == 0.0]
    contacts = traj.contacts[traj.contacts["t_s"] == 0.0]
    assert len(contacts) == 3 * len(scenario.spheres)
    stress = hg.love_weber(hg.contact_set(first, contacts, cell_m=(length[0],) * 3),
                           length[0] ** 3)
    assert stress.mean_Pa == pytest.approx(pressure[0], rel=1e-9)
    assert np.abs(traj.particles[["vx_m_s", "vy_m_s", "vz_m_s"]].to_numpy()).max() < 1e-9
