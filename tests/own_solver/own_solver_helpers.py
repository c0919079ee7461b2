"""Scenario builders and measurements shared by the own_solver tests.

Measurements follow docs/contracts.md: contact start and end are the interpolated zero crossings of
the
overlap; the restitution is the normal relative speed at the end over that at the start. The
speed at a crossing is taken on its free-flight side (extrapolated from the two samples outside
the contact): a Hooke dashpot force jumps at the crossing, so the sampled velocity has a kink
there, and interpolating across it would mix in up to half a step of contact force — an O(dt)
sampling artefact, not a property of the contact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

import own_solver as dem

RIGID = dem.Material(youngs_modulus_Pa=math.inf, poisson_ratio=0.3)


def sphere_mass(radius, density):
    return density * 4.0 / 3.0 * math.pi * radius**3


def hertz_impact(effective_modulus, effective_radius, effective_mass, speed):
    """δ_max, F_max, t_c of an elastic Hertz impact at relative speed v
    (docs/theory.md#elastic-normal-impact)."""
    overlap = (
        15.0 * effective_mass * speed**2 / (16.0 * effective_modulus * math.sqrt(effective_radius))
    ) ** 0.4
    force = 4.0 / 3.0 * effective_modulus * math.sqrt(effective_radius) * overlap**1.5
    # 2 (15/16)^{2/5} ∫₀¹ dx/√(1 − x^{5/2}) = 2.86827...
    duration = (
        2.868265 * (effective_mass**2 / (effective_radius * effective_modulus**2 * speed)) ** 0.2
    )
    return overlap, force, duration


@dataclass
class Impact:
    t_start: float
    t_end: float
    speed_in: float
    speed_out: float
    max_overlap: float

    @property
    def restitution(self):
        return self.speed_out / self.speed_in

    @property
    def duration(self):
        return self.t_end - self.t_start


def first_impact(t, overlap, approach_rate):
    """Interpolated first contact: overlap crosses 0 upwards, then downwards."""
    t, overlap, approach_rate = map(np.asarray, (t, overlap, approach_rate))
    up = np.flatnonzero((overlap[:-1] <= 0) & (overlap[1:] > 0))
    assert up.size, "no contact"
    k = up[0]
    down = np.flatnonzero((overlap[k + 1 : -1] > 0) & (overlap[k + 2 :] <= 0))
    assert down.size, "contact does not end"
    m = k + 1 + down[0]

    def crossing(a, outside):
        """Time of the crossing between samples a and a + 1, and the speed there on the free-flight
        side, extrapolated linearly from the two samples ``outside`` and ``outside`` ± 1."""
        s = overlap[a] / (overlap[a] - overlap[a + 1])
        time = t[a] + s * (t[a + 1] - t[a])
        other = outside - 1 if outside == a else outside + 1
        slope = (approach_rate[other] - approach_rate[outside]) / (t[other] - t[outside])
        return time, approach_rate[outside] + slope * (time - t[outside])

    t0, v0 = crossing(k, k)
    t1, v1 = crossing(m, m + 1)
    return Impact(t0, t1, v0, -v1, float(overlap[k : m + 2].max()))


def wall_impacts(result, radius, wall_height=0.0):
    """{id: Impact} for spheres falling along −z onto a wall z = wall_height."""
    out = {}
    for sphere_id, rows in result.particles.groupby("id"):
        r = radius[sphere_id - 1] if np.ndim(radius) else radius
        overlap = r - (rows.z_m.to_numpy() - wall_height)
        out[sphere_id] = first_impact(rows.t_s.to_numpy(), overlap, -rows.vz_m_s.to_numpy())
    return out


def pair_impact(result, id_a, id_b, radius_a, radius_b):
    """Impact of spheres id_a and id_b (normal relative speed from positions and velocities)."""
    p = result.particles
    a, b = p[p.id == id_a], p[p.id == id_b]
    xa = a[["x_m", "y_m", "z_m"]].to_numpy()
    xb = b[["x_m", "y_m", "z_m"]].to_numpy()
    va = a[["vx_m_s", "vy_m_s", "vz_m_s"]].to_numpy()
    vb = b[["vx_m_s", "vy_m_s", "vz_m_s"]].to_numpy()
    d = xb - xa
    dist = np.linalg.norm(d, axis=1)
    n = d / dist[:, None]
    approach = -np.einsum("ij,ij->i", vb - va, n)
    return first_impact(a.t_s.to_numpy(), radius_a + radius_b - dist, approach)


def spheres_above_wall(radii, speeds, density, gap_steps, dt, spacing=None):
    """One sphere per (radius, speed), side by side along x, each starting ``gap_steps`` steps of
    flight above the wall z = 0 and moving down."""
    radii = np.asarray(radii, dtype=float)
    speeds = np.asarray(speeds, dtype=float)
    spacing = 4.0 * radii.max() if spacing is None else spacing
    n = radii.size
    position = np.zeros((n, 3))
    position[:, 0] = spacing * np.arange(n)
    position[:, 2] = radii + gap_steps * speeds * dt
    velocity = np.zeros((n, 3))
    velocity[:, 2] = -speeds
    return dem.Spheres(
        position_m=position, velocity_m_s=velocity, radius_m=radii, density_kg_m3=density
    )
