"""The critical time step (docs/contracts.md: every mode, damping included) and what run does above
it.

The closed forms: an undamped sphere on a wall 2√(m/k), two spheres 2√(m*/k); a damped mode
2(√(1+ζ²) − ζ)/ω; a sticking sphere's tangential–rotational mode ω² = 3.5 k_t/m with
ζ = √(3.5·5/6) ζ_e (Hertz), with a rolling spring ω² = (3 + √6.5) k_t/m. The limits are sharp:
just below them a damped resting contact settles, just above it does not.
"""

import math
import re

import numpy as np
import pytest
from own_solver_helpers import RIGID, sphere_mass

import own_solver as dem
from own_solver.damping import damping_ratio
from own_solver.integrator import stable_time_step

RADIUS, DENSITY = 0.01, 2500.0
YOUNGS, POISSON = 1.0e8, 0.3
MATERIAL = dem.Material(youngs_modulus_Pa=YOUNGS, poisson_ratio=POISSON)
MASS = sphere_mass(RADIUS, DENSITY)
WALL = dem.Wall(point_m=(0, 0, 0), normal=(0, 0, 1), material=1)
OVERLAP = 0.01 * RADIUS  # the default max_overlap_m
E_STAR = YOUNGS / (1 - POISSON**2)  # on a rigid wall
G_STAR = YOUNGS / (2 * (1 + POISSON)) / (2 - POISSON)
S_N = 2 * E_STAR * math.sqrt(RADIUS * OVERLAP)
K_T = 8 * G_STAR * math.sqrt(RADIUS * OVERLAP)
ELASTIC = dict(restitution=1.0, friction=0.0)


def one_sphere_on_a_wall(contact=None, scaling=1.0, **model):
    return dem.Model(
        spheres=dem.Spheres(position_m=[[0, 0, RADIUS]], radius_m=RADIUS, density_kg_m3=DENSITY),
        materials=(MATERIAL, RIGID),
        walls=(WALL,),
        contact=dem.ContactLaw(**ELASTIC) if contact is None else contact,
        density_scaling=scaling,
        **model,
    )


def test_the_damped_stability_limit_is_two_over_omega_at_zero_damping_and_shrinks_with_it():
    assert float(stable_time_step(10.0, 0.0)) == pytest.approx(0.2, rel=1e-15)
    assert float(stable_time_step(1.0, 1.0)) == pytest.approx(2 * (math.sqrt(2) - 1), rel=1e-15)
    zetas = np.linspace(0, 3, 31)
    assert np.all(np.diff(stable_time_step(1.0, zetas)) < 0)
    assert float(stable_time_step(0.0, 0.5)) == math.inf


def test_one_undamped_frictionless_sphere_on_a_wall_gives_two_sqrt_m_over_tangent_stiffness():
    estimate = dem.critical_time_step(one_sphere_on_a_wall())
    assert estimate.dt_crit_s == pytest.approx(2 * math.sqrt(MASS / S_N), rel=1e-12)
    assert estimate.omega_max_rad_s == pytest.approx(math.sqrt(S_N / MASS), rel=1e-12)
    assert "normal mode of sphere 1" in estimate.limited_by
    deeper = dem.critical_time_step(one_sphere_on_a_wall(), max_overlap_m=16 * OVERLAP)
    assert deeper.dt_crit_s == pytest.approx(estimate.dt_crit_s / 2, rel=1e-12)  # S_n ∝ √δ


def test_hooke_gives_two_sqrt_m_over_k_n_and_a_given_tangential_stiffness_counts_with_its_lever():
    hooke = dem.ContactLaw(normal_model="hooke", normal_stiffness_N_m=1e4, **ELASTIC)
    assert dem.critical_time_step(one_sphere_on_a_wall(hooke)).dt_crit_s == pytest.approx(
        2 * math.sqrt(MASS / 1e4), rel=1e-12)
    sticky = dem.ContactLaw(normal_model="hooke", normal_stiffness_N_m=1e4,
                            tangential_stiffness_N_m=4e4, restitution=1.0, friction=0.5)
    lever = RADIUS - OVERLAP / 2
    # the tangential spring on the contact point u + ℓθ: ω² = k_t (1/m + ℓ²/I)
    omega2 = 4e4 * (1 / MASS + lever**2 / (0.4 * MASS * RADIUS**2))
    assert dem.critical_time_step(one_sphere_on_a_wall(sticky)).dt_crit_s == pytest.approx(
        2 / math.sqrt(omega2), rel=1e-12)


def test_two_spheres_give_two_sqrt_m_star_over_k():
    model = dem.Model(
        spheres=dem.Spheres(
            position_m=[[0, 0, 0], [0.1, 0, 0]], radius_m=RADIUS, density_kg_m3=DENSITY
        ),
        materials=(MATERIAL,),
        contact=dem.ContactLaw(normal_model="hooke", normal_stiffness_N_m=1e4, **ELASTIC),
    )
    assert dem.critical_time_step(model).dt_crit_s == pytest.approx(
        2 * math.sqrt(MASS / 2 / 1e4), rel=1e-12
    )
    hertz = dem.Model(spheres=model.spheres, materials=(MATERIAL,),
                      contact=dem.ContactLaw(**ELASTIC))
    stiffness = 2 * YOUNGS / (2 * (1 - POISSON**2)) * math.sqrt(RADIUS / 2 * OVERLAP)
    assert dem.critical_time_step(hertz).dt_crit_s == pytest.approx(
        2 * math.sqrt(MASS / 2 / stiffness), rel=1e-12
    )


@pytest.mark.parametrize("law", ["clamp_corrected", "standard"])
@pytest.mark.parametrize("restitution", [0.9, 0.5, 0.1])
def test_a_damped_normal_contact_has_the_half_step_limit_of_its_damping_ratio(law, restitution):
    contact = dem.ContactLaw(restitution=restitution, friction=0.0, damping_law=law)
    estimate = dem.critical_time_step(one_sphere_on_a_wall(contact))
    zeta = math.sqrt(5 / 6) * damping_ratio(restitution, law)  # c_n/(2√(m S_n)) for Hertz
    expected = 2 * (math.sqrt(1 + zeta**2) - zeta) / math.sqrt(S_N / MASS)
    assert estimate.dt_crit_s == pytest.approx(expected, rel=1e-12)
    assert estimate.detail["zeta_normal"] == pytest.approx(zeta, rel=1e-12)


def test_a_sticking_sphere_counts_its_tangential_rotational_mode_with_its_damping():
    contact = dem.ContactLaw(restitution=0.5, friction=0.5)
    estimate = dem.critical_time_step(one_sphere_on_a_wall(contact), max_overlap_m=1e-9)
    lever = RADIUS - 0.5e-9
    k_t = 8 * G_STAR * math.sqrt(RADIUS * 1e-9)
    omega = math.sqrt(k_t * (1 / MASS + lever**2 / (0.4 * MASS * RADIUS**2)))
    assert omega == pytest.approx(math.sqrt(3.5 * k_t / MASS), rel=1e-6)
    zeta = math.sqrt(3.5 * 5 / 6) * damping_ratio(0.5, "clamp_corrected")
    assert estimate.detail["zeta_tangential-rotational"] == pytest.approx(zeta, rel=1e-6)
    assert estimate.dt_crit_s == pytest.approx(2 * (math.sqrt(1 + zeta**2) - zeta) / omega,
                                               rel=1e-6)
    assert "tangential-rotational" in estimate.limited_by


def test_a_rolling_spring_stiffens_the_tangential_rotational_mode_to_3_plus_sqrt_6_5():
    contact = dem.ContactLaw(restitution=1.0, friction=0.5, rolling_friction=0.1)
    estimate = dem.critical_time_step(one_sphere_on_a_wall(contact), max_overlap_m=1e-9)
    k_t = 8 * G_STAR * math.sqrt(RADIUS * 1e-9)
    # K = k_t [[1, R], [R, 2 R²]], M = diag(m, 2/5 m R²): λ² − 6λ + 2.5 = 0
    assert estimate.detail["omega_tangential-rotational_rad_s"] == pytest.approx(
        math.sqrt((3 + math.sqrt(6.5)) * k_t / MASS), rel=1e-6)


def test_background_viscous_damping_adds_c_over_two_omega_to_every_mode():
    plain = dem.critical_time_step(one_sphere_on_a_wall())
    omega = plain.omega_max_rad_s
    viscous = dem.critical_time_step(one_sphere_on_a_wall(
        global_damping=dem.GlobalDamping(viscous_1_s=omega)))
    zeta = 0.5
    assert viscous.dt_crit_s == pytest.approx(2 * (math.sqrt(1 + zeta**2) - zeta) / omega,
                                              rel=1e-12)


def resting_sphere(contact, speed=1e-4):
    """A sphere at its static overlap under gravity, kicked along x and z."""
    weight = MASS * 9.81
    overlap = (weight / (4 / 3 * E_STAR * math.sqrt(RADIUS))) ** (2 / 3)
    return dem.Model(
        spheres=dem.Spheres(position_m=[[0, 0, RADIUS - overlap]], radius_m=RADIUS,
                            density_kg_m3=DENSITY, velocity_m_s=[[speed, 0, -speed]]),
        materials=(MATERIAL, RIGID), walls=(WALL,), contact=contact,
    ), overlap


@pytest.mark.parametrize("contact", [
    dem.ContactLaw(restitution=0.5, friction=0.5),
    dem.ContactLaw(restitution=0.2, friction=0.5, rolling_friction=0.1),
    dem.ContactLaw(restitution=0.1, friction=0.5, damping_law="standard",
                   tension_at_separation=True),
], ids=["sticking", "rolling-resistance", "strong-damping-with-tension"])
def test_the_limit_is_sharp_a_damped_resting_contact_settles_below_it_and_chatters_above(
        contact):
    model, overlap = resting_sphere(contact)
    dt_crit = dem.critical_time_step(model, max_overlap_m=overlap).dt_crit_s

    def late_speed(fraction):
        """Largest contact-point slip (v_x − R ω_y) and normal speed late in the run."""
        result = dem.run(model, fraction * dt_crit, 4000 * dt_crit, output_every=50,
                         force_dt=True, max_overlap_m=overlap, kernel="numpy")
        last = result.particles[result.particles.t_s >= 3000 * dt_crit]
        slip = last.vx_m_s - (RADIUS - overlap) * last.wy_rad_s
        return float(max(np.abs(slip).max(), np.abs(last.vz_m_s).max()))

    # the kick of 1e-4 m/s has decayed (the sphere rolls on at 5/7 of it; with rolling
    # resistance a slow rocking mode that only the rolling spring holds is left, 1e-6 m/s)
    assert late_speed(0.97) < 5e-6
    try:
        above = late_speed(1.05)
    except dem.InstabilityError:
        above = math.inf
    assert above > 1e-5


def test_rayleigh_time_and_density_scaling():
    shear = YOUNGS / (2 * (1 + POISSON))
    rayleigh = math.pi * RADIUS * math.sqrt(DENSITY / shear) / (0.1631 * POISSON + 0.8766)
    plain = dem.critical_time_step(one_sphere_on_a_wall())
    scaled = dem.critical_time_step(one_sphere_on_a_wall(scaling=25.0))
    assert plain.rayleigh_s == pytest.approx(rayleigh, rel=1e-12)
    assert scaled.dt_crit_s == pytest.approx(5 * plain.dt_crit_s, rel=1e-12)
    assert scaled.rayleigh_s == pytest.approx(5 * plain.rayleigh_s, rel=1e-12)


def bonded_pair(fixed=None, velocity=None):
    return dem.Model(
        spheres=dem.Spheres(
            position_m=[[0, 0, 0], [2 * RADIUS, 0, 0]], radius_m=RADIUS, density_kg_m3=DENSITY,
            fixed=fixed, velocity_m_s=velocity),
        materials=(MATERIAL,),
        gravity_m_s2=(0, 0, 0),
        contact=dem.ContactLaw(normal_model="hooke", normal_stiffness_N_m=1.0, **ELASTIC),
        bonds=dem.Bonds(i=[0], j=[1], youngs_modulus_Pa=1e9, poisson_ratio=0.25,
                        radius_m=RADIUS, tensile_strength_Pa=math.inf,
                        shear_strength_Pa=math.inf),
    )


def test_bonds_add_their_axial_shear_bending_and_twisting_modes():
    estimate = dem.critical_time_step(bonded_pair())
    area, inertia = math.pi * RADIUS**2, math.pi * RADIUS**4 / 4
    length, shear_modulus = 2 * RADIUS, 1e9 / 2.5
    axial, k_s = 1e9 * area / length, shear_modulus * area / length
    k_b, k_tw = 1e9 * inertia / length, shear_modulus * 2 * inertia / length
    sphere_i = 0.4 * MASS * RADIUS**2
    assert estimate.detail["omega_normal_rad_s"] == pytest.approx(
        math.sqrt(2 * (axial + 1.0) / MASS), rel=1e-12)
    assert estimate.detail["omega_twisting_rad_s"] == pytest.approx(
        math.sqrt(2 * k_tw / sphere_i), rel=1e-12)
    # shear with lever L/2 and bending: K = 2 [[k_s, k_s L/2], [k_s L/2, k_s L²/4 + k_b]]
    half = length / 2
    stiffness = 2 * np.array([[k_s, k_s * half], [k_s * half, k_s * half**2 + k_b]])
    mass = np.diag([MASS, sphere_i])
    omega2 = max(np.linalg.eigvals(np.linalg.solve(mass, stiffness)).real)
    assert estimate.detail["omega_tangential-rotational_rad_s"] == pytest.approx(
        math.sqrt(omega2), rel=1e-9)


def moving_bonded_dimer():
    """A free sphere bonded to a fixed one, vibrating (its true ω is √(k/m); Gershgorin 2k/m)."""
    return bonded_pair(fixed=[True, False], velocity=[[0, 0, 0], [0.01, 0.01, 0]])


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
