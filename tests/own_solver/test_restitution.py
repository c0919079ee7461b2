"""Restitution from the damping laws (docs/theory.md#damping-from-the-coefficient-of-restitution):
Hooke and Hertz, zero gravity, several
impact speeds at once (one sphere per speed, side by side above one rigid wall)."""

import math

import numpy as np
import pytest
from own_solver_helpers import RIGID, hertz_impact, pair_impact, sphere_mass, wall_impacts

import own_solver as dem
from own_solver import damping

RADIUS, DENSITY = 0.01, 2500.0
MATERIAL = dem.Material(youngs_modulus_Pa=1.0e8, poisson_ratio=0.3)
HOOKE_STIFFNESS = 1.0e5
SPEEDS = (0.1, 1.0, 3.0)
GAP_STEPS = np.array([2.3, 2.6, 2.9])  # different phases of the first touch within a step
RESTITUTIONS = (0.1, 0.2, 0.3, 0.5, 0.7, 0.9, 1.0)
# docs/theory.md#the-linear-spring-dashpot: e of a clamped contact damped with the standard ζ(e)
CLAMPED_TABLE = {
    0.1: 0.2527,
    0.2: 0.3249,
    0.3: 0.3971,
    0.5: 0.5503,
    0.7: 0.7182,
    0.9: 0.9020,
    1.0: 1.0,
}
REGIMES = {  # name: (damping_law, tension_at_separation)
    "tension allowed, standard law": ("standard", True),
    "clamped, clamp_corrected law": ("clamp_corrected", False),
    "clamped, standard law": ("standard", False),
}


def contact_time(normal_model, e, speed):
    """Approximate duration of the contact at ``speed``, to size the time step and the run."""
    mass = sphere_mass(RADIUS, DENSITY)
    if normal_model == "hooke":
        return math.sqrt(mass / HOOKE_STIFFNESS) * math.sqrt(math.pi**2 + math.log(e) ** 2)
    modulus = MATERIAL.youngs_modulus_Pa / (1 - MATERIAL.poisson_ratio**2)
    return hertz_impact(modulus, RADIUS, mass, speed)[2] * (1.3 if e < 1 else 1.0)


#: The half-step dashpot's first-order error in e is kept below this (the workbench's rule,
#: Case.default_dt), a fifth of the 5e-3 the tests ask for.
RESOLUTION = 1e-3


def resolved_dt(dt, normal_model, e, law, tension, mass, speed, modulus, radius):
    """``dt``, or the finer step that keeps the half-step dashpot's error in e below
    RESOLUTION: ζ² (ω dt)/2 |d ln e/dζ| (damping.half_step_restitution_error), with
    ω = √(S_n(δ_max)/m*) (Hertz) or √(k/m*) (Hooke)."""
    if normal_model == "hooke":
        omega = math.sqrt(HOOKE_STIFFNESS / mass)
    else:
        overlap = hertz_impact(modulus, radius, mass, speed)[0]
        omega = math.sqrt(2 * modulus * math.sqrt(radius * overlap) / mass)
    per = damping.half_step_restitution_error(damping.damping_ratio(e, law), 1.0, not tension)
    return min(dt, RESOLUTION / (per * omega)) if per > 0 else dt


def drop(normal_model, e, regime, steps_per_contact=100):
    law, tension = REGIMES[regime]
    contact = dem.ContactLaw(
        normal_model=normal_model,
        normal_stiffness_N_m=HOOKE_STIFFNESS if normal_model == "hooke" else None,
        restitution=e,
        friction=0.0,
        damping_law=law,
        tension_at_separation=tension,
    )
    durations = [contact_time(normal_model, e, v) for v in SPEEDS]
    modulus = MATERIAL.youngs_modulus_Pa / (1 - MATERIAL.poisson_ratio**2)
    dt = resolved_dt(min(durations) / steps_per_contact, normal_model, e, law, tension,
                     sphere_mass(RADIUS, DENSITY), max(SPEEDS), modulus, RADIUS)
    position = np.zeros((len(SPEEDS), 3))
    position[:, 0] = 4 * RADIUS * np.arange(len(SPEEDS))
    position[:, 2] = RADIUS + GAP_STEPS * np.array(SPEEDS) * dt
    velocity = np.zeros_like(position)
    velocity[:, 2] = -np.array(SPEEDS)
    model = dem.Model(
        spheres=dem.Spheres(
            position_m=position, velocity_m_s=velocity, radius_m=RADIUS, density_kg_m3=DENSITY
        ),
        materials=(MATERIAL, RIGID),
        walls=(dem.Wall(point_m=(0, 0, 0), normal=(0, 0, 1), material=1),),
        contact=contact,
        gravity_m_s2=(0, 0, 0),
    )
    # a clamped contact separates with overlap left, which closes at e v: allow ~ t_c/(π e) for it
    duration = max(durations) * (1.3 + (0.0 if tension else 1.0 / (math.pi * e))) + 10 * dt
    result = dem.run(model, dt, duration)
    return [impact.restitution for impact in wall_impacts(result, RADIUS).values()]


def expected_restitution(e, regime):
    return CLAMPED_TABLE[e] if regime == "clamped, standard law" else e


@pytest.mark.parametrize("e", RESTITUTIONS)
@pytest.mark.parametrize("regime", list(REGIMES))
@pytest.mark.parametrize("normal_model", ["hooke", "hertz"])
def test_measured_restitution_matches_the_damping_law_at_every_impact_speed(
    normal_model, regime, e, measured
):
    expected = expected_restitution(e, regime)
    values = drop(normal_model, e, regime)
    for speed, value in zip(SPEEDS, values, strict=True):
        measured(f"e at v={speed:g} m/s", value, expected)
        assert value == pytest.approx(expected, rel=5e-3)
    # independent of the impact speed
    assert max(values) - min(values) <= 2.5e-3 * expected


def test_clamped_standard_table_is_the_closed_form_used_above():
    for e, clamped in CLAMPED_TABLE.items():
        value = float(damping.clamped_restitution(damping.zeta_from_restitution(e)))
        assert value == pytest.approx(clamped, abs=6e-5)


@pytest.mark.parametrize("normal_model", ["hooke", "hertz"])
@pytest.mark.parametrize("e", [0.2, 0.6])
def test_sphere_sphere_restitution_uses_the_effective_mass(normal_model, e, measured):
    """Two unequal spheres, head on (m* = m₁m₂/(m₁+m₂) enters the dashpot), clamp_corrected."""
    radii, speed = (RADIUS, 1.5 * RADIUS), 1.0
    mass = (
        sphere_mass(RADIUS, DENSITY)
        * sphere_mass(1.5 * RADIUS, DENSITY)
        / (sphere_mass(RADIUS, DENSITY) + sphere_mass(1.5 * RADIUS, DENSITY))
    )
    if normal_model == "hooke":
        duration = math.sqrt(mass / HOOKE_STIFFNESS) * math.sqrt(math.pi**2 + math.log(e) ** 2)
    else:
        modulus = MATERIAL.youngs_modulus_Pa / (2 * (1 - MATERIAL.poisson_ratio**2))
        duration = (
            1.3 * hertz_impact(modulus, RADIUS * 1.5 * RADIUS / (2.5 * RADIUS), mass, speed)[2]
        )
    modulus = MATERIAL.youngs_modulus_Pa / (2 * (1 - MATERIAL.poisson_ratio**2))
    dt = resolved_dt(duration / 100, normal_model, e, "clamp_corrected", False, mass, speed,
                     modulus, RADIUS * 1.5 * RADIUS / (2.5 * RADIUS))
    gap = 2.45 * speed * dt
    model = dem.Model(
        spheres=dem.Spheres(
            position_m=[[-radii[0] - gap / 2, 0, 0], [radii[1] + gap / 2, 0, 0]],
            velocity_m_s=[[speed / 2, 0, 0], [-speed / 2, 0, 0]],
            radius_m=radii,
            density_kg_m3=DENSITY,
        ),
        materials=(MATERIAL,),
        gravity_m_s2=(0, 0, 0),
        contact=dem.ContactLaw(
            normal_model=normal_model,
            normal_stiffness_N_m=HOOKE_STIFFNESS if normal_model == "hooke" else None,
            restitution=e,
            friction=0.0,
        ),
    )
    result = dem.run(model, dt, duration * (1.3 + 1 / (math.pi * e)) + 10 * dt)
    value = pair_impact(result, 1, 2, *radii).restitution
    measured("e sphere-sphere", value, e)
    assert value == pytest.approx(e, rel=5e-3)
