"""Global (numerical) damping on a single bonded oscillator: a free sphere bonded to a fixed one,
set vibrating along the bond axis."""

import math

import numpy as np
import pytest
from own_solver_helpers import sphere_mass

import own_solver as dem

RADIUS, DENSITY, YOUNGS = 0.01, 1000.0, 1.0e7


def oscillator(damping):
    model = dem.Model(
        spheres=dem.Spheres(
            position_m=[[0, 0, 0], [2 * RADIUS, 0, 0]],
            velocity_m_s=[[0, 0, 0], [0.01, 0, 0]],
            radius_m=RADIUS,
            density_kg_m3=DENSITY,
            fixed=[True, False],
        ),
        materials=(dem.Material(youngs_modulus_Pa=YOUNGS, poisson_ratio=0.25),),
        bonds=dem.Bonds(
            i=[0],
            j=[1],
            youngs_modulus_Pa=YOUNGS,
            poisson_ratio=0.25,
            radius_m=RADIUS,
            tensile_strength_Pa=math.inf,
            shear_strength_Pa=math.inf,
        ),
        gravity_m_s2=(0, 0, 0),
        global_damping=damping,
    )
    stiffness = YOUNGS * math.pi * RADIUS**2 / (2 * RADIUS)
    omega = math.sqrt(stiffness / sphere_mass(RADIUS, DENSITY))
    return model, omega


def extremes(result):
    """Signed displacement at each turning point (a parabola through three samples)."""
    p = result.particles[result.particles.id == 2]
    x = p.x_m.to_numpy() - 2 * RADIUS
    v = p.vx_m_s.to_numpy()
    turn = np.flatnonzero(np.sign(v[1:]) != np.sign(v[:-1]))
    values = []
    for k in turn:
        a, b, c = x[k - 1], x[k], x[k + 1]
        curvature = a - 2 * b + c
        values.append(b - (c - a) ** 2 / (8 * curvature) if curvature != 0 else b)
    return np.array(values)


@pytest.mark.parametrize("alpha", [0.1, 0.3, 0.7])
def test_local_damping_shrinks_the_amplitude_by_sqrt_one_minus_over_one_plus_alpha_per_half_cycle(
    alpha, measured
):
    model, omega = oscillator(dem.GlobalDamping(local=alpha))
    period = 2 * math.pi / omega
    result = dem.run(model, period / 200, 4.2 * period)
    amplitude = np.abs(extremes(result))
    ratios = amplitude[1:] / amplitude[:-1]
    expected = math.sqrt((1 - alpha) / (1 + alpha))
    assert len(ratios) >= 5
    for ratio in ratios[:6]:
        measured("amplitude ratio per half cycle", ratio, expected)
        assert ratio == pytest.approx(expected, rel=1e-2)
    # the first quarter cycle runs away from equilibrium only: A₁ = (v₀/ω) √(1/(1+α))
    assert amplitude[0] == pytest.approx(0.01 / omega / math.sqrt(1 + alpha), rel=1e-2)


def test_viscous_global_damping_decays_the_amplitude_as_exp_minus_c_t_over_two(measured):
    coefficient = 2000.0  # 1/s: damping ratio c/(2ω) ≈ 0.16
    model, omega = oscillator(dem.GlobalDamping(viscous_1_s=coefficient))
    period = 2 * math.pi / omega
    result = dem.run(model, period / 200, 4.2 * period)
    amplitude = np.abs(extremes(result))
    damped = math.sqrt(omega**2 - coefficient**2 / 4)
    expected = math.exp(-coefficient / 2 * math.pi / damped)
    measured("amplitude ratio per half cycle", amplitude[2] / amplitude[1], expected)
    assert amplitude[2] / amplitude[1] == pytest.approx(expected, rel=1e-2)
    ledger = result.energy
    assert ledger.dissipated_global_damping_J.iloc[-1] > 0.9 * ledger.kinetic_J.iloc[0]
    assert np.abs(ledger.balance_error_J).max() < 1e-3 * ledger.kinetic_J.iloc[0]
