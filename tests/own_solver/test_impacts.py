"""Elastic Hertz impacts against the closed forms of docs/theory.md#elastic-normal-impact (the
Chung & Ooi T1–T3 cases)."""

import numpy as np
import pytest
from own_solver_helpers import RIGID, hertz_impact, pair_impact, sphere_mass, wall_impacts

import own_solver as dem

STEPS_PER_CONTACT = 200
START_GAP_STEPS = 2.37  # a fraction, so that no sample falls exactly on the first touch

# name: (E, ν, ρ, R, speeds, the docs/theory.md#chung-and-ooi-normal-impact-numbers row at the
# first speed: δ_max µm, F_max kN, t_c µs)
WALL_CASES = {
    "T2 Al alloy on rigid plane": (
        7.0e10,
        0.30,
        2699.0,
        0.10,
        (0.2, 0.05, 1.0),
        (49.72, 11.370, 731.7),
    ),
    "T2 Mg alloy on rigid plane": (4.0e10, 0.35, 1800.0, 0.10, (0.2, 0.5), (52.12, 7.233, 767.1)),
    "T3 Al oxide on rigid plane": (
        3.8e11,
        0.23,
        4000.0,
        0.0025,
        (3.9, 1.0),
        (8.089, 0.6154, 6.105),
    ),
    "T3 cast iron on rigid plane": (
        1.0e11,
        0.25,
        7000.0,
        0.0025,
        (3.9, 10.0),
        (17.19, 0.5068, 12.97),
    ),
    # docs/theory.md#lecture-stiffness-against-hertz-and-mindlin item 5: a wall of the sphere's own
    # material halves E* (the diagnostic numbers)
    "T2 Mg alloy on a same-material wall": (
        4.0e10,
        0.35,
        1800.0,
        0.10,
        (0.2,),
        (68.8, 5.48, 1012.0),
    ),
}
# two identical spheres, each at ±v (relative 2v)
PAIR_CASES = {
    "T1 glass spheres at ±10 m/s": (
        4.8e10,
        0.20,
        2800.0,
        0.01,
        (10.0, 2.0),
        (274.11, 10.697, 40.34),
    ),
    "T1 limestone spheres at ±10 m/s": (
        2.0e10,
        0.25,
        2500.0,
        0.01,
        (10.0, 1.0),
        (368.30, 7.108, 54.20),
    ),
}


def _check(measured, label, impact, fmax, overlap, force, duration):
    measured(f"{label} max overlap (m)", impact.max_overlap, overlap)
    measured(f"{label} max force (N)", fmax, force)
    measured(f"{label} contact time (s)", impact.duration, duration)
    measured(f"{label} rebound ratio", impact.restitution, 1.0)
    assert impact.max_overlap == pytest.approx(overlap, rel=5e-3)
    assert fmax == pytest.approx(force, rel=5e-3)
    assert impact.duration == pytest.approx(duration, rel=1e-2)
    assert impact.restitution == pytest.approx(1.0, rel=1e-3)


@pytest.mark.parametrize("case", list(WALL_CASES))
def test_hertz_sphere_wall_impact_matches_the_closed_forms(case, measured):
    youngs, poisson, density, radius, speeds, table = WALL_CASES[case]
    same_material = "same-material" in case
    material = dem.Material(youngs_modulus_Pa=youngs, poisson_ratio=poisson)
    modulus = youngs / ((2.0 if same_material else 1.0) * (1.0 - poisson**2))
    mass = sphere_mass(radius, density)
    expected = [hertz_impact(modulus, radius, mass, v) for v in speeds]
    dt = min(e[2] for e in expected) / STEPS_PER_CONTACT
    n = len(speeds)
    position = np.zeros((n, 3))
    position[:, 0] = 4.0 * radius * np.arange(n)
    position[:, 2] = radius + START_GAP_STEPS * np.array(speeds) * dt
    velocity = np.zeros((n, 3))
    velocity[:, 2] = -np.array(speeds)
    model = dem.Model(
        spheres=dem.Spheres(
            position_m=position, velocity_m_s=velocity, radius_m=radius, density_kg_m3=density
        ),
        materials=(material, RIGID),
        walls=(dem.Wall(point_m=(0, 0, 0), normal=(0, 0, 1), material=0 if same_material else 1),),
        contact=dem.ContactLaw(restitution=1.0, friction=0.35),
        gravity_m_s2=(0, 0, 0),
    )
    result = dem.run(model, dt, (START_GAP_STEPS + 6) * dt + 1.05 * max(e[2] for e in expected))
    impacts = wall_impacts(result, radius)
    for k, (overlap, force, duration) in enumerate(expected):
        fmax = result.contacts[result.contacts.i == k + 1].fn_N.max()
        _check(measured, f"v={speeds[k]:g}", impacts[k + 1], fmax, overlap, force, duration)
    overlap, force, duration = expected[0]  # the closed forms reproduce the docs/theory.md numbers
    assert (overlap * 1e6, force / 1e3, duration * 1e6) == pytest.approx(table, rel=2e-3)


@pytest.mark.parametrize("case", list(PAIR_CASES))
def test_hertz_sphere_sphere_impact_matches_the_closed_forms(case, measured):
    youngs, poisson, density, radius, speeds, table = PAIR_CASES[case]
    material = dem.Material(youngs_modulus_Pa=youngs, poisson_ratio=poisson)
    modulus = youngs / (2.0 * (1.0 - poisson**2))
    mass = sphere_mass(radius, density)
    expected = [hertz_impact(modulus, radius / 2, mass / 2, 2 * v) for v in speeds]
    dt = min(e[2] for e in expected) / STEPS_PER_CONTACT
    positions, velocities = [], []
    for k, v in enumerate(speeds):
        half_gap = 0.5 * START_GAP_STEPS * 2 * v * dt
        positions += [
            [-radius - half_gap, 4 * radius * k, 0.0],
            [radius + half_gap, 4 * radius * k, 0.0],
        ]
        velocities += [[v, 0.0, 0.0], [-v, 0.0, 0.0]]
    model = dem.Model(
        spheres=dem.Spheres(
            position_m=positions, velocity_m_s=velocities, radius_m=radius, density_kg_m3=density
        ),
        materials=(material,),
        contact=dem.ContactLaw(restitution=1.0, friction=0.35),
        gravity_m_s2=(0, 0, 0),
    )
    result = dem.run(model, dt, (START_GAP_STEPS + 6) * dt + 1.05 * max(e[2] for e in expected))
    for k, (overlap, force, duration) in enumerate(expected):
        impact = pair_impact(result, 2 * k + 1, 2 * k + 2, radius, radius)
        fmax = result.contacts[result.contacts.i == 2 * k + 1].fn_N.max()
        _check(measured, f"v=±{speeds[k]:g}", impact, fmax, overlap, force, duration)
    overlap, force, duration = expected[0]
    assert (overlap * 1e6, force / 1e3, duration * 1e6) == pytest.approx(table, rel=1e-3)
