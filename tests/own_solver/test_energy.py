"""Energy: conservation in an elastic impact, and the ledger of a damped, frictional run."""

import math

import numpy as np
import pytest
from own_solver_helpers import RIGID, hertz_impact, sphere_mass

import own_solver as dem
from own_solver.energy import DISSIPATED_TERMS, ELASTIC_TERMS

RADIUS, DENSITY = 0.01, 2500.0
MATERIAL = dem.Material(youngs_modulus_Pa=1.0e7, poisson_ratio=0.3)


@pytest.mark.parametrize("geometry", ["sphere_wall", "sphere_sphere"])
def test_kinetic_energy_survives_an_elastic_frictionless_impact_at_dt_tc_over_200(
    geometry, measured
):
    speed = 1.0
    mass = sphere_mass(RADIUS, DENSITY)
    if geometry == "sphere_wall":
        modulus = MATERIAL.youngs_modulus_Pa / (1 - MATERIAL.poisson_ratio**2)
        duration = hertz_impact(modulus, RADIUS, mass, speed)[2]
        dt = duration / 200
        spheres = dem.Spheres(
            position_m=[[0, 0, RADIUS + 2.4 * speed * dt]],
            velocity_m_s=[[0.3, 0, -speed]],
            radius_m=RADIUS,
            density_kg_m3=DENSITY,
        )
        walls = (dem.Wall(point_m=(0, 0, 0), normal=(0, 0, 1), material=1),)
    else:
        modulus = MATERIAL.youngs_modulus_Pa / (2 * (1 - MATERIAL.poisson_ratio**2))
        duration = hertz_impact(modulus, RADIUS / 2, mass / 2, 2 * speed)[2]
        dt = duration / 200
        gap = 2.4 * 2 * speed * dt
        spheres = dem.Spheres(
            position_m=[[0, 0, 0], [2 * RADIUS + gap, 0.3 * RADIUS, 0]],
            velocity_m_s=[[speed, 0, 0], [-speed, 0, 0]],
            radius_m=RADIUS,
            density_kg_m3=DENSITY,
        )
        walls = ()
    model = dem.Model(
        spheres=spheres,
        materials=(MATERIAL, RIGID),
        walls=walls,
        gravity_m_s2=(0, 0, 0),
        contact=dem.ContactLaw(restitution=1.0, friction=0.0),
    )
    result = dem.run(model, dt, 1.5 * duration, output_every=10)
    energy = result.energy
    assert energy.elastic_J.iloc[-1] == 0.0  # apart again
    before, after = energy.kinetic_J.iloc[0], energy.kinetic_J.iloc[-1]
    measured("kinetic energy after (J)", after, before)
    assert after == pytest.approx(before, rel=1e-5)
    assert energy.elastic_J.max() > 0.3 * before  # there was an impact
    assert (energy.dissipated_J == 0).all()


#: the mechanics of LIGGGHTS's tangential rule (workbench.engines.liggghts), whose levers are
#: own_solver's (the LAMMPS and YADE levers do work no ledger entry holds: docstring below)
SPRING_CAP = {"tangential_cap": "spring", "tangential_frame": "project",
              "friction_limit": "sampled"}


def damped_frictional_model(normal_model, history="displacement", rule=None):
    """Three spheres thrown, spinning, into a corner (a floor and a tilted wall of the spheres'
    own material): gravity, damping from e = 0.5, friction, rolling friction and a little
    viscous global damping."""
    contact = dem.ContactLaw(
        tangential_history=history,
        **(rule or {}),
        normal_model=normal_model,
        normal_stiffness_N_m=2.0e3 if normal_model == "hooke" else None,
        restitution=0.5,
        friction=0.4,
        rolling_friction=0.05,
    )
    spheres = dem.Spheres(
        position_m=[[0, 0, 0.03], [0.03, 0, 0.05], [0, 0.025, 0.08]],
        velocity_m_s=[[0.3, 0, -0.5], [-0.4, 0.1, 0], [0.1, -0.2, -1.0]],
        angular_velocity_rad_s=[[0, 20, 0], [5, 0, -10], [0, 0, 30]],
        radius_m=RADIUS,
        density_kg_m3=DENSITY,
    )
    return dem.Model(
        spheres=spheres,
        materials=(MATERIAL, RIGID),
        contact=contact,
        walls=(
            dem.Wall(point_m=(0, 0, 0), normal=(0, 0, 1), material=1),
            dem.Wall(point_m=(-0.02, 0, 0), normal=(1, 0, 0.3), material=0),
        ),
        global_damping=dem.GlobalDamping(viscous_1_s=0.5),
    )


@pytest.mark.parametrize(("normal_model", "history", "rule"), [
    ("hertz", "displacement", None), ("hertz", "force_rescaled", None),
    ("hertz", "force", None), ("hertz", "displacement_rescaled", None),
    ("hertz", "displacement", SPRING_CAP), ("hooke", "displacement", None)])
def test_ledger_balances_to_a_thousandth_of_the_total_at_every_output_step(
        normal_model, history, rule, measured):
    """Every tangential history's energy is booked. On a Hertz contact only ``force_rescaled``
    is passive: a displacement spring (f = k_t(δ) ξ) gains energy as k_t grows, a force kept
    while k_t shrinks (``force``) releases some, and the ledger shows the gain as negative
    friction loss (own_solver.tangential.rescale_spring). (The LAMMPS and YADE rules turn the
    contact point with other levers than they apply the torque at, work no ledger entry holds:
    they are left out.)"""
    result = dem.run(damped_frictional_model(normal_model, history, rule), 2.0e-5, 0.2,
                     output_every=10)
    energy = result.energy
    # potential energy is measured from the floor, so the total is positive
    total = (
        energy.kinetic_J[0] + energy.rotational_J[0] + energy.potential_J[0] + energy.elastic_J[0]
    )
    worst = energy.balance_error_J.abs().max()
    measured("max |balance error| / total", worst / total, 0.0)
    assert worst < 1e-3 * total
    # every mechanism was active and dissipated (never created) energy
    creates = normal_model == "hertz" and history != "force_rescaled"
    for name in ("contact_damping", "friction", "rolling", "global_damping"):
        column = energy[f"dissipated_{name}_J"]
        assert column.iloc[-1] > 1e-4 * total, name
        falls = (np.diff(column) < -1e-12 * total).any()
        assert falls == (creates and name == "friction"), name
    assert energy.dissipated_J.iloc[-1] > 0.5 * total
    # the totals are the sums of their parts
    np.testing.assert_allclose(
        energy.elastic_J, sum(energy[f"elastic_{n}_J"] for n in ELASTIC_TERMS), rtol=1e-12
    )
    np.testing.assert_allclose(
        energy.dissipated_J, sum(energy[f"dissipated_{n}_J"] for n in DISSIPATED_TERMS), rtol=1e-12
    )
    balance = (
        energy.kinetic_J
        + energy.rotational_J
        + energy.potential_J
        + energy.elastic_J
        + energy.dissipated_J
        - energy.external_work_J
        - total
    )
    np.testing.assert_allclose(energy.balance_error_J, balance, atol=1e-12 * total)


def test_external_work_of_a_load_is_booked(measured):
    """A free sphere pushed by a constant force F over time t gains F²t²/(2m) = the work."""
    force, duration = 0.2, 0.05
    model = dem.Model(
        spheres=dem.Spheres(position_m=[[0, 0, 0]], radius_m=RADIUS, density_kg_m3=DENSITY),
        materials=(MATERIAL,),
        gravity_m_s2=(0, 0, 0),
        loads=(dem.Load(sphere=0, direction=(0, 3, 4), times_s=(0.0,), forces_N=(force,)),),
    )
    result = dem.run(model, 1e-4, duration, output_every=100)
    mass = sphere_mass(RADIUS, DENSITY)
    work = result.energy.external_work_J.iloc[-1]
    measured("external work (J)", work, force**2 * duration**2 / (2 * mass))
    assert work == pytest.approx(force**2 * duration**2 / (2 * mass), rel=1e-9)
    assert result.energy.kinetic_J.iloc[-1] == pytest.approx(work, rel=1e-9)
    final = result.particles.iloc[-1]
    assert (final.y_m, final.z_m) == pytest.approx(
        (0.6 * force * duration**2 / (2 * mass), 0.8 * force * duration**2 / (2 * mass)), rel=1e-9
    )
    assert math.isclose(final.fx_N, 0.0) and math.isclose(final.fz_N, 0.0)  # loads are not in f
