"""A sphere on an incline (gravity tilted over a flat wall), and rolling resistance
(docs/theory.md#friction-slope-and-rolling)."""

import math

import numpy as np
import pytest
from own_solver_helpers import RIGID, sphere_mass

import own_solver as dem

RADIUS, DENSITY, G = 0.01, 2500.0, 9.81
MATERIAL = dem.Material(youngs_modulus_Pa=1.0e7, poisson_ratio=0.3)
MU = 0.2
CRITICAL_SLOPE = math.degrees(math.atan(3.5 * MU))  # rolling below, sliding above


def sphere_on_wall(slope_deg, friction, rolling_friction=0.0, speed=0.0):
    """The sphere at rest (or rolling at ``speed``) at its static overlap; dt = t_c/100 of the
    small-oscillation contact time π√(m/S_n)."""
    theta = math.radians(slope_deg)
    mass = sphere_mass(RADIUS, DENSITY)
    modulus = MATERIAL.youngs_modulus_Pa / (1 - MATERIAL.poisson_ratio**2)
    overlap = (mass * G * math.cos(theta) / (4 / 3 * modulus * math.sqrt(RADIUS))) ** (2 / 3)
    stiffness = 2 * modulus * math.sqrt(RADIUS * overlap)
    model = dem.Model(
        spheres=dem.Spheres(
            position_m=[[0, 0, RADIUS - overlap]],
            velocity_m_s=[[speed, 0, 0]],
            angular_velocity_rad_s=[[0, speed / (RADIUS - overlap / 2), 0]],
            radius_m=RADIUS,
            density_kg_m3=DENSITY,
        ),
        materials=(MATERIAL, RIGID),
        walls=(dem.Wall(point_m=(0, 0, 0), normal=(0, 0, 1), material=1),),
        contact=dem.ContactLaw(
            restitution=0.5, friction=friction, rolling_friction=rolling_friction
        ),
        gravity_m_s2=(G * math.sin(theta), 0.0, -G * math.cos(theta)),
    )
    return model, math.pi * math.sqrt(mass / stiffness) / 100, overlap


@pytest.mark.parametrize("slope_deg", [20.0, 0.97 * CRITICAL_SLOPE, 1.03 * CRITICAL_SLOPE, 45.0])
def test_sphere_rolls_at_five_sevenths_g_sin_theta_or_slides_at_g_sin_minus_mu_cos(
    slope_deg, measured
):
    model, dt, overlap = sphere_on_wall(slope_deg, MU)
    result = dem.run(model, dt, 0.12)
    p = result.particles
    window = p.t_s > 0.04  # after the start-up transient of the tangential spring
    acceleration = np.polyfit(p.t_s[window], p.vx_m_s[window], 1)[0]
    theta = math.radians(slope_deg)
    rolls = math.tan(theta) <= 3.5 * MU
    expected = (
        5 / 7 * G * math.sin(theta) if rolls else G * (math.sin(theta) - MU * math.cos(theta))
    )
    measured("rolling a (m/s2)" if rolls else "sliding a (m/s2)", acceleration, expected)
    assert acceleration == pytest.approx(expected, rel=5e-3)
    spin_rate = np.polyfit(p.t_s[window], p.wy_rad_s[window], 1)[0]
    slip = p.vx_m_s.to_numpy() - p.wy_rad_s.to_numpy() * (RADIUS - overlap / 2)
    if rolls:
        assert spin_rate * RADIUS == pytest.approx(expected, rel=5e-3)
        assert abs(slip[-1]) < 1e-4 * p.vx_m_s.iloc[-1]
    else:  # spin-up α = 5/2 μ g cos θ r/R², slip grows at g (sin θ − μ cos θ) − α r (r = R − δ/2)
        lever = RADIUS - overlap / 2
        angular = 2.5 * MU * G * math.cos(theta) * lever / RADIUS**2
        assert spin_rate == pytest.approx(angular, rel=5e-3)
        slip_rate = np.polyfit(p.t_s[window], slip[window.to_numpy()], 1)[0]
        measured("slip acceleration (m/s2)", slip_rate, expected - angular * lever)
        assert slip_rate == pytest.approx(expected - angular * lever, rel=1e-2)


@pytest.mark.parametrize(("rolling_friction", "speed"), [(0.2, 0.1), (0.3, 0.15)])
def test_rolling_resistance_stops_a_rolling_sphere_after_seven_v_squared_over_ten_mu_r_g(
    rolling_friction, speed, measured
):
    stop_time = 7 * speed / (5 * rolling_friction * G)
    model, dt, _ = sphere_on_wall(0.0, 0.5, rolling_friction, speed)
    result = dem.run(model, dt, 1.15 * stop_time)
    t, x, v = (result.particles[c].to_numpy() for c in ("t_s", "x_m", "vx_m_s"))
    k = np.flatnonzero(v <= 0.0)[0]
    s = v[k - 1] / (v[k - 1] - v[k])
    distance = x[k - 1] + s * (x[k] - x[k - 1])
    measured("stopping distance (m)", distance, 7 * speed**2 / (10 * rolling_friction * G))
    measured("stopping time (s)", t[k - 1] + s * (t[k] - t[k - 1]), stop_time)
    assert distance == pytest.approx(7 * speed**2 / (10 * rolling_friction * G), rel=2e-2)
    assert t[k - 1] + s * (t[k] - t[k - 1]) == pytest.approx(stop_time, rel=2e-2)
