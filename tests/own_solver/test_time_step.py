"""The critical time step (DESIGN.md: 2/ω_max, Gershgorin) and what run does above it."""

import math
import re

import numpy as np
import pytest
from own_solver_helpers import RIGID, sphere_mass

import own_solver as dem

RADIUS, DENSITY = 0.01, 2500.0
YOUNGS, POISSON = 1.0e8, 0.3
MATERIAL = dem.Material(youngs_modulus_Pa=YOUNGS, poisson_ratio=POISSON)
MASS = sphere_mass(RADIUS, DENSITY)
WALL = dem.Wall(point_m=(0, 0, 0), normal=(0, 0, 1), material=1)


def one_sphere_on_a_wall(contact=None, scaling=1.0):
    return dem.Model(
        spheres=dem.Spheres(position_m=[[0, 0, RADIUS]], radius_m=RADIUS, density_kg_m3=DENSITY),
        materials=(MATERIAL, RIGID),
        walls=(WALL,),
        contact=dem.ContactLaw() if contact is None else contact,
        density_scaling=scaling,
    )


def test_one_sphere_on_a_wall_gives_two_sqrt_m_over_k_with_hertz_tangent_stiffness_at_max_overlap():
    overlap = 0.01 * RADIUS  # the default max_overlap_m
    stiffness = (
        2 * YOUNGS / (1 - POISSON**2) * math.sqrt(RADIUS * overlap)
    )  # S_n > k_t = 8G*√(Rδ) here
    estimate = dem.critical_time_step(one_sphere_on_a_wall())
    assert estimate.dt_crit_s == pytest.approx(2 * math.sqrt(MASS / stiffness), rel=1e-12)
    assert estimate.omega_max_rad_s == pytest.approx(2 / estimate.dt_crit_s, rel=1e-15)
    deeper = dem.critical_time_step(one_sphere_on_a_wall(), max_overlap_m=16 * overlap)
    assert deeper.dt_crit_s == pytest.approx(estimate.dt_crit_s / 2, rel=1e-12)  # S_n ∝ √δ


def test_one_sphere_on_a_wall_with_hooke_gives_two_sqrt_m_over_k_n():
    estimate = dem.critical_time_step(
        one_sphere_on_a_wall(dem.ContactLaw(normal_model="hooke", normal_stiffness_N_m=1e4))
    )
    assert estimate.dt_crit_s == pytest.approx(2 * math.sqrt(MASS / 1e4), rel=1e-12)
    stiffer_tangent = dem.ContactLaw(
        normal_model="hooke", normal_stiffness_N_m=1e4, tangential_stiffness_N_m=4e4
    )
    assert dem.critical_time_step(one_sphere_on_a_wall(stiffer_tangent)).dt_crit_s == pytest.approx(
        2 * math.sqrt(MASS / 4e4), rel=1e-12
    )


def test_two_spheres_give_two_sqrt_m_star_over_k():
    model = dem.Model(
        spheres=dem.Spheres(
            position_m=[[0, 0, 0], [0.1, 0, 0]], radius_m=RADIUS, density_kg_m3=DENSITY
        ),
        materials=(MATERIAL,),
        contact=dem.ContactLaw(normal_model="hooke", normal_stiffness_N_m=1e4),
    )
    assert dem.critical_time_step(model).dt_crit_s == pytest.approx(
        2 * math.sqrt(MASS / 2 / 1e4), rel=1e-12
    )
    hertz = dem.Model(spheres=model.spheres, materials=(MATERIAL,))
    overlap = 0.01 * RADIUS
    stiffness = 2 * YOUNGS / (2 * (1 - POISSON**2)) * math.sqrt(RADIUS / 2 * overlap)
    assert dem.critical_time_step(hertz).dt_crit_s == pytest.approx(
        2 * math.sqrt(MASS / 2 / stiffness), rel=1e-12
    )


def test_rayleigh_time_and_density_scaling():
    shear = YOUNGS / (2 * (1 + POISSON))
    rayleigh = math.pi * RADIUS * math.sqrt(DENSITY / shear) / (0.1631 * POISSON + 0.8766)
    plain = dem.critical_time_step(one_sphere_on_a_wall())
    scaled = dem.critical_time_step(one_sphere_on_a_wall(scaling=25.0))
    assert plain.rayleigh_s == pytest.approx(rayleigh, rel=1e-12)
    assert scaled.dt_crit_s == pytest.approx(5 * plain.dt_crit_s, rel=1e-12)
    assert scaled.rayleigh_s == pytest.approx(5 * plain.rayleigh_s, rel=1e-12)


def test_bonds_add_their_axial_stiffness_and_a_rotational_bound():
    bonded = dem.Model(
        spheres=dem.Spheres(
            position_m=[[0, 0, 0], [2 * RADIUS, 0, 0]], radius_m=RADIUS, density_kg_m3=DENSITY
        ),
        materials=(MATERIAL,),
        contact=dem.ContactLaw(normal_model="hooke", normal_stiffness_N_m=1.0),
        bonds=dem.Bonds(
            i=[0],
            j=[1],
            youngs_modulus_Pa=1e9,
            poisson_ratio=0.25,
            radius_m=RADIUS,
            tensile_strength_Pa=math.inf,
            shear_strength_Pa=math.inf,
        ),
    )
    axial = 1e9 * math.pi * RADIUS**2 / (2 * RADIUS)
    estimate = dem.critical_time_step(bonded)
    assert estimate.detail["omega_translational_rad_s"] == pytest.approx(
        math.sqrt(2 * (axial + 1.0) / MASS), rel=1e-12
    )
    shear_lever = 1e9 / 2.5 * math.pi * RADIUS**2 / (2 * RADIUS) * RADIUS**2
    assert estimate.detail["omega_rotational_rad_s"] == pytest.approx(
        math.sqrt(2 * shear_lever / (0.4 * MASS * RADIUS**2)), rel=1e-12
    )


def moving_bonded_dimer():
    """A free sphere bonded to a fixed one, vibrating (its true ω is √(k/m); Gershgorin 2k/m)."""
    return dem.Model(
        spheres=dem.Spheres(
            position_m=[[0, 0, 0], [2 * RADIUS, 0, 0]],
            velocity_m_s=[[0, 0, 0], [0.01, 0.01, 0]],
            radius_m=RADIUS,
            density_kg_m3=DENSITY,
            fixed=[True, False],
        ),
        materials=(MATERIAL,),
        gravity_m_s2=(0, 0, 0),
        bonds=dem.Bonds(
            i=[0],
            j=[1],
            youngs_modulus_Pa=YOUNGS,
            poisson_ratio=0.25,
            radius_m=RADIUS,
            tensile_strength_Pa=math.inf,
            shear_strength_Pa=math.inf,
        ),
    )


def test_a_time_step_above_the_critical_one_is_refused_naming_both_values():
    model = moving_bonded_dimer()
    dt_crit = dem.critical_time_step(model).dt_crit_s
    with pytest.raises(dem.TimeStepError) as refused:
        dem.run(model, 1.5 * dt_crit, 100 * dt_crit)
    message = str(refused.value)
    assert f"{1.5 * dt_crit:.6g}" in message and f"{dt_crit:.6g}" in message
    assert refused.value.dt_s == 1.5 * dt_crit and refused.value.dt_crit_s == dt_crit
    assert re.search("force_dt", message)
    dem.run(model, dt_crit, 10 * dt_crit)  # exactly critical is allowed


def test_a_forced_time_step_above_the_critical_one_blows_up_and_is_detected():
    model = moving_bonded_dimer()
    dt_crit = dem.critical_time_step(model).dt_crit_s
    with pytest.raises(dem.InstabilityError) as blown:
        dem.run(model, 1.6 * dt_crit, 1000 * dt_crit, force_dt=True)
    error = blown.value
    assert error.result.status == "unstable" and "energy" in error.reason
    assert 0 <= error.t_s < 100 * dt_crit
    assert error.result.energy.t_s.max() <= error.t_s
    assert np.isfinite(error.result.particles[["x_m", "vx_m_s"]].to_numpy()).all()


def test_a_run_at_the_critical_time_step_stays_stable_and_unflagged():
    model = moving_bonded_dimer()
    dt_crit = dem.critical_time_step(model).dt_crit_s
    result = dem.run(model, dt_crit, 2000 * dt_crit, output_every=100)
    energy = result.energy
    total = (energy.kinetic_J + energy.rotational_J + energy.elastic_J).to_numpy()
    # near ω dt = 2 velocity Verlet's sampled energy swings widely, but it must not grow
    half = total.size // 2
    assert result.status == "ok" and total[half:].max() < 1.05 * total[:half].max()
