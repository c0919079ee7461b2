"""Synthetic trajectories from exact curves, sampled like an engine's output.

The impact curves come from the dimensional equation of motion integrated here, to 1e-12, by
a code path independent of ``workbench.cases.theory`` (no scaling, no series start): the
observables extracted from them must reproduce the theory to far better than the tolerances.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from workbench.trajectory import Trajectory

ZERO = np.zeros


def particles_frame(t, sphere_id, pos, vel, force, omega=None) -> pd.DataFrame:
    n = len(t)
    omega = np.zeros((n, 3)) if omega is None else omega
    return pd.DataFrame({"t_s": t, "id": np.full(n, sphere_id),
                         "x_m": pos[:, 0], "y_m": pos[:, 1], "z_m": pos[:, 2],
                         "vx_m_s": vel[:, 0], "vy_m_s": vel[:, 1], "vz_m_s": vel[:, 2],
                         "wx_rad_s": omega[:, 0], "wy_rad_s": omega[:, 1],
                         "wz_rad_s": omega[:, 2],
                         "fx_N": force[:, 0], "fy_N": force[:, 1], "fz_N": force[:, 2]})


def normal_motion(*, model, m_star, e_star=None, r_star=None, k=None, zeta=0.0, clamped=True,
                  gap, speed, gravity=0.0, t_grid):
    """Overlap δ(t), its rate and the contact force on the sampling grid, for a body of mass
    m* released ``gap`` before contact at approach speed ``speed`` (gravity pushing it on).

    Hertz: F = 4/3 E*√R* δ^{3/2} + 2√(5/6) ζ √(m* S_n) δ̇, S_n = 2E*√(R*δ); Hooke:
    F = kδ + 2ζ√(m* k) δ̇; clamped at zero when ``clamped``.
    """

    def contact_force(d, dd):
        if d <= 0.0:
            return 0.0
        if model == "hertz":
            s_n = 2.0 * e_star * math.sqrt(r_star * d)
            f = 4.0 / 3.0 * e_star * math.sqrt(r_star) * d**1.5 \
                + 2.0 * math.sqrt(5.0 / 6.0) * zeta * math.sqrt(m_star * s_n) * dd
        else:
            f = k * d + 2.0 * zeta * math.sqrt(m_star * k) * dd
        return max(f, 0.0) if clamped else f

    def rhs(_t, y):
        d, dd = y
        return [dd, gravity - contact_force(d, dd) / m_star]

    sol = solve_ivp(rhs, (t_grid[0], t_grid[-1]), [-gap, speed], method="DOP853", rtol=1e-12,
                    atol=1e-18, dense_output=True, max_step=(t_grid[-1] - t_grid[0]) / 2000)
    d, dd = sol.sol(t_grid)
    f = np.array([contact_force(a, b) for a, b in zip(d, dd, strict=True)])
    return d, dd, f


def wall_impact_trajectory(radius, t, d, dd, f) -> Trajectory:
    """Sphere 1 above the plane z = 0 with overlap d: z = R − d, v_z = −ḋ, F_z = F."""
    n = len(t)
    pos = np.column_stack([ZERO(n), ZERO(n), radius - d])
    vel = np.column_stack([ZERO(n), ZERO(n), -dd])
    force = np.column_stack([ZERO(n), ZERO(n), f])
    return Trajectory(particles=particles_frame(t, 1, pos, vel, force))


def pair_impact_trajectory(radius, t, d, dd, f) -> Trajectory:
    """Spheres 1 (−x) and 2 (+x) moving symmetrically with overlap d."""
    n = len(t)
    half = radius - d / 2.0
    p1 = np.column_stack([-half, ZERO(n), ZERO(n)])
    p2 = np.column_stack([half, ZERO(n), ZERO(n)])
    v1 = np.column_stack([dd / 2.0, ZERO(n), ZERO(n)])
    f1 = np.column_stack([-f, ZERO(n), ZERO(n)])
    frames = [particles_frame(t, 1, p1, v1, f1), particles_frame(t, 2, p2, -v1, -f1)]
    return Trajectory(particles=pd.concat(frames, ignore_index=True))


def output_grid(scenario) -> np.ndarray:
    """The output times of a scenario: every ``output_every`` steps from 0 to n_steps."""
    steps = np.arange(0, scenario.n_steps + 1, scenario.output_every)
    return steps * scenario.dt_s
