"""The tables report the force at t_s (k δ + c δ̇, the dashpot at full weight), as LIGGGHTS,
LAMMPS and YADE report it, while the integration keeps the onset-weighted dashpot of the step
next to a surface crossing (normal.dashpot_onset_weight), so that e is unchanged."""

import math

import numpy as np
import pytest
from own_solver_helpers import RIGID, sphere_mass, wall_impacts

import own_solver as dem
from own_solver import damping

RADIUS, DENSITY, STIFFNESS, SPEED = 0.01, 2500.0, 1.0e5, 1.0


def clamped_hooke_drop(e, gap_steps):
    mass = sphere_mass(RADIUS, DENSITY)
    duration = math.sqrt(mass / STIFFNESS) * math.sqrt(math.pi**2 + math.log(e) ** 2)
    dt = duration / 100
    model = dem.Model(
        spheres=dem.Spheres(
            position_m=[[0.0, 0.0, RADIUS + gap_steps * SPEED * dt]],
            velocity_m_s=[[0.0, 0.0, -SPEED]],
            radius_m=RADIUS,
            density_kg_m3=DENSITY,
        ),
        materials=(dem.Material(youngs_modulus_Pa=1e8, poisson_ratio=0.3), RIGID),
        walls=(dem.Wall(point_m=(0, 0, 0), normal=(0, 0, 1), material=1),),
        contact=dem.ContactLaw(
            normal_model="hooke", normal_stiffness_N_m=STIFFNESS, restitution=e, friction=0.0
        ),
        gravity_m_s2=(0, 0, 0),
    )
    return model, dt, dem.run(model, dt, 3 * duration)


@pytest.mark.parametrize("gap_steps", [2.1, 2.5, 2.9])
def test_reported_normal_force_is_k_delta_plus_c_delta_dot_at_every_row_including_the_first(
    gap_steps, measured
):
    e = 0.5
    model, dt, result = clamped_hooke_drop(e, gap_steps)
    p, c = result.particles, result.contacts
    z = p.z_m.to_numpy()
    # the solver's damping velocity (integrator.py) from the table: the half-step velocity
    # that moved the positions into the row, v_half(t_k) = (z_k − z_{k-1})/dt
    v_half = np.full_like(z, np.nan)
    v_half[1:] = np.diff(z) / dt
    c_n = float(
        damping.hooke_damping_coefficient(
            damping.damping_ratio(e, "clamp_corrected"), STIFFNESS, sphere_mass(RADIUS, DENSITY)
        )
    )
    row = np.searchsorted(p.t_s.to_numpy(), c.t_s.to_numpy())
    assert c.size and np.all(row >= 2)
    overlap = c.overlap_m.to_numpy()
    expected = np.maximum(STIFFNESS * overlap + c_n * (-v_half[row]), 0.0)
    force_max = expected.max()
    error = np.abs(c.fn_N.to_numpy() - expected)
    measured("max |fn − (kδ + cδ̇)| / F_max", error.max() / force_max, 0.0)
    assert error.max() <= 1e-9 * force_max
    # the first contact row is where the onset weight acts: there the weighted force differs
    first = 0
    assert expected[first] > 0.0 and c.fn_N.iloc[first] == pytest.approx(expected[first], rel=1e-9)
    # the particles table shows the same force (the wall pushes up: fz = fn)
    np.testing.assert_allclose(
        p.fz_N.to_numpy()[row], c.fn_N.to_numpy(), rtol=0, atol=1e-12 * force_max
    )
    # and the integration is unchanged: e still comes out as the clamp_corrected law says
    (impact,) = wall_impacts(result, RADIUS).values()
    measured("e (clamped Hooke, reported-force run)", impact.restitution, e)
    assert impact.restitution == pytest.approx(e, rel=5e-3)
