"""Liquid bridges: the Willett force–gap law, formation at first touch, rupture at the Lian
distance (docs/theory.md#liquid-bridges)."""

import math

import numpy as np
import pytest
from own_solver_helpers import RIGID, hertz_impact, sphere_mass

import own_solver as dem
from own_solver import capillary

RADIUS, DENSITY = 1.0e-3, 2500.0
MATERIAL = dem.Material(youngs_modulus_Pa=1.0e7, poisson_ratio=0.3)
TENSION, VOLUME, ANGLE = 0.072, 1.0e-11, 0.2
RUPTURE = (1 + ANGLE / 2) * VOLUME ** (1 / 3)  # Lian et al. (1993)
SPEED = 0.3


def willett(gap, effective_radius):
    """Willett et al. (2000) with S⁺ = (S/2)√(2R*/V), written out independently of the solver."""
    s_plus = np.maximum(gap, 0.0) / 2 * np.sqrt(2 * effective_radius / VOLUME)
    return (
        4
        * math.pi
        * TENSION
        * effective_radius
        * math.cos(ANGLE)
        / (1 + 2.1 * s_plus + 10 * s_plus**2)
    )


@pytest.fixture(scope="module")
def bounce():
    """Sphere 1 falls onto a wall and sphere 3 onto a fixed sphere 2, each from half the rupture
    distance, elastic contact: the bridge must not exist on the way in, form at touch, hold
    through the rebound and rupture at S_c."""
    position = [
        [0, 0, RADIUS + 0.5 * RUPTURE],
        [0.01, 0, 4 * RADIUS],
        [0.01, 0, 6 * RADIUS + 0.5 * RUPTURE],
    ]
    velocity = [[0, 0, -SPEED], [0, 0, 0], [0, 0, -SPEED]]
    model = dem.Model(
        spheres=dem.Spheres(
            position_m=position,
            velocity_m_s=velocity,
            radius_m=RADIUS,
            density_kg_m3=DENSITY,
            fixed=[False, True, False],
        ),
        materials=(MATERIAL, RIGID),
        walls=(dem.Wall(point_m=(0, 0, 0), normal=(0, 0, 1), material=1),),
        contact=dem.ContactLaw(restitution=1.0, friction=0.0),
        gravity_m_s2=(0, 0, 0),
        capillary=dem.Capillary(
            volume_m3=VOLUME, surface_tension_N_m=TENSION, contact_angle_rad=ANGLE
        ),
    )
    modulus = MATERIAL.youngs_modulus_Pa / (1 - MATERIAL.poisson_ratio**2)
    dt = hertz_impact(modulus, RADIUS, sphere_mass(RADIUS, DENSITY), SPEED)[2] / 100
    return dem.run(model, dt, 4 * RUPTURE / SPEED)


@pytest.mark.parametrize(("pair", "effective_radius"), [((1, -1), RADIUS), ((2, 3), RADIUS / 2)])
def test_bridge_force_follows_the_willett_gap_law_and_its_contact_limits(
    bounce, pair, effective_radius, measured
):
    rows = bounce.contacts[(bounce.contacts.i == pair[0]) & (bounce.contacts.j == pair[1])]
    gap = -rows.overlap_m.to_numpy()
    force = -rows.capillary_N.to_numpy()
    np.testing.assert_allclose(force, willett(gap, effective_radius), rtol=1e-12)
    # touching: constant at 4πγR* cos θ, i.e. 2πγR cos θ for equal spheres, 4πγR cos θ on a plate
    limit = 4 * math.pi * TENSION * effective_radius * math.cos(ANGLE)
    measured("bridge force at contact (N)", force[gap <= 0].min(), limit)
    np.testing.assert_allclose(force[gap <= 0], limit, rtol=1e-14)
    # fn_N is contact plus bridge; while apart it is the bridge alone
    np.testing.assert_allclose(rows.fn_N.to_numpy()[gap > 0], -force[gap > 0], rtol=1e-14)


@pytest.mark.parametrize(("sphere", "pair"), [(1, (1, -1)), (3, (2, 3))])
def test_bridge_forms_at_first_touch_and_ruptures_at_the_lian_distance(
    bounce, sphere, pair, measured
):
    p = bounce.particles
    me = p[p.id == sphere]
    partner_z = 0.0 if pair[1] < 0 else p[p.id == 2].z_m.iloc[0] + RADIUS
    gap = me.z_m.to_numpy() - RADIUS - partner_z
    t = me.t_s.to_numpy()
    rows = bounce.contacts[(bounce.contacts.i == pair[0]) & (bounce.contacts.j == pair[1])]
    first_touch = t[np.argmax(gap < 0)]
    assert rows.t_s.min() == first_touch  # nothing on the way in, though gap < S_c
    assert gap[t < first_touch].max() < RUPTURE
    last = rows.t_s.max()
    assert gap[t == last][0] < RUPTURE <= gap[np.searchsorted(t, last) + 1]  # ruptures at S_c ...
    measured("largest bridged gap (m)", gap[t == last][0], RUPTURE)
    assert gap[t == last][0] == pytest.approx(RUPTURE, rel=2e-2)
    after = t > last
    assert gap[after].max() > 2 * RUPTURE  # ... and stays ruptured beyond it
    force = me[["fx_N", "fy_N", "fz_N"]].to_numpy()
    assert np.all(force[after] == 0.0)


def test_a_ruptured_bridge_has_released_its_stored_energy_into_the_ledger(bounce):
    energy = bounce.energy
    stored_at_rupture = energy.dissipated_capillary_J.iloc[-1]
    assert stored_at_rupture > 0
    total = energy.kinetic_J.iloc[0]
    assert np.abs(energy.balance_error_J).max() < 1e-3 * total


def test_generalised_willett_law_is_willetts_form_for_equal_spheres():
    """F = 2πγR cos θ/(1 + 2.1 S⁺ + 10 S⁺²), S⁺ = (S/2)√(R/V) for two spheres of radius R."""
    gap = np.linspace(0.0, RUPTURE, 50)
    s_plus = gap / 2 * math.sqrt(RADIUS / VOLUME)
    willett_equal = (
        2 * math.pi * RADIUS * TENSION * math.cos(ANGLE) / (1 + 2.1 * s_plus + 10 * s_plus**2)
    )
    np.testing.assert_allclose(
        capillary.willett_force(gap, RADIUS / 2, VOLUME, TENSION, ANGLE), willett_equal, rtol=1e-14
    )
    assert capillary.rupture_distance(VOLUME, ANGLE) == pytest.approx(RUPTURE, rel=1e-15)


def test_bridge_energy_is_the_integral_of_the_force():
    gap = np.linspace(0.0, RUPTURE, 2001)
    force = capillary.willett_force(gap, RADIUS, VOLUME, TENSION, ANGLE)
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (force[1:] + force[:-1]) * np.diff(gap))])
    np.testing.assert_allclose(
        capillary.bridge_energy(gap, RADIUS, VOLUME, TENSION, ANGLE),
        integral,
        rtol=1e-6,
        atol=1e-18,
    )
    assert capillary.bridge_energy(-1e-6, RADIUS, VOLUME, TENSION, ANGLE) == pytest.approx(
        -force[0] * 1e-6
    )
