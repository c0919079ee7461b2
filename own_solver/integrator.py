"""Velocity Verlet (kick–drift–kick), translational and rotational, and global damping.

One step from t to t + dt (lecture, "Explicit: Velocity Verlet"; spheres have isotropic inertia,
so ω obeys I dω/dt = T like v obeys m dv/dt = F):

    v(t + dt/2) = v(t) + a(t) dt/2                  half kick
    x(t + dt)   = x(t) + v(t + dt/2) dt             drift
    a(t + dt)   = F(x(t + dt), v(t + dt/2))/m       forces
    v(t + dt)   = v(t + dt/2) + a(t + dt) dt/2      half kick

Positions, velocities and forces are all known at the same time t + dt. Forces that depend on
velocity (the contact dashpots, global damping) are evaluated with the half-step velocity
v(t + dt/2), the velocity that moved the positions over the step — the choice LIGGGHTS and
LAMMPS make (their ``initial_integrate`` leaves v(t + dt/2) in the velocity array when the pair
styles run) and YADE's leapfrog makes too (its force at x(n) sees v(n − 1/2)). Its stability
limit for a damped mode is derived in :func:`stable_time_step`.

Why not a second-order estimate of v(t + dt) such as v(t + dt/2) + a(t) dt/2 (what this solver
used before): it extrapolates, and its limit ω dt < 2(√(1 + 4ζ²) − 2ζ) is smaller than the
half-step velocity's (0.83 against 1.24 at ζ = 0.5, 0.47 against 0.83 at ζ = 1), so a step the
other engines run stably made it blow up. The half-step velocity is
first-order in the damping force (c v(t + dt/2) = c v(t + dt) + O(ζ ω dt)); the cases resolve a
damped contact finely enough that this stays far inside the tolerances (``Case.default_dt``,
measured there).
"""

from __future__ import annotations

import math

import numpy as np

from .elementwise import sign


def stable_time_step(omega, zeta):
    """The largest stable dt of a mode ẍ + 2ζω ẋ + ω² x = 0 under velocity Verlet with the
    damping force evaluated at the half-step velocity: dt < 2(√(1 + ζ²) − ζ)/ω.

    Derivation. With x_n at t_n and the damping at v_{n+1/2} = (x_{n+1} − x_n)/dt, velocity
    Verlet is the central difference x_{n+1} − 2x_n + x_{n−1} = −h² x_n − 2ζh (x_n − x_{n−1}),
    h = ω dt. Its characteristic polynomial z² + (h² + 2ζh − 2) z + (1 − 2ζh) has both roots
    inside the unit circle (Jury's conditions) iff 0 < ζh < 1 and 4 − h² − 4ζh > 0, i.e.
    h < 2(√(1 + ζ²) − ζ) (the second bound is the tighter one for every ζ ≥ 0). At ζ = 0 this
    is the undamped limit ω dt < 2; at ζ = 1 it is 0.83 × 2/ω. ``omega`` = 0 gives inf.
    """
    omega = np.asarray(omega, dtype=np.float64)
    zeta = np.asarray(zeta, dtype=np.float64)
    factor = 2.0 * (np.sqrt(1.0 + zeta * zeta) - zeta)
    with np.errstate(divide="ignore"):
        return np.where(omega > 0.0, factor / np.where(omega > 0.0, omega, 1.0), math.inf)


def half_kick(velocity, acceleration, dt):
    """v + a dt/2."""
    return velocity + (0.5 * dt) * acceleration


def drift(position, velocity, dt):
    """x + v dt."""
    return position + dt * velocity


def acceleration(force, inertial_mass, fixed):
    """a = F/m (0 for fixed spheres); the same with torque and moment of inertia."""
    return np.where(fixed[:, None], 0.0, force / inertial_mass[:, None])


def local_damping(unbalanced, velocity, alpha):
    """Cundall's local non-viscous damping F_d = −α |F| sign(v), per component (PFC; O'Sullivan
    2011 §3.9). It removes a fraction of the work of the unbalanced force without the frequency
    dependence of a dashpot: an oscillator loses √((1−α)/(1+α)) of its amplitude per half cycle.
    Componentwise, so it depends on the axes (not objective)."""
    return -alpha * np.abs(unbalanced) * sign(velocity)


def viscous_damping(velocity, inertial_mass, coefficient):
    """F_d = −c m v (and −c I ω): a background viscous drag, c in 1/s (elementwise: an (N, 3)
    velocity takes an (N, 1) mass)."""
    return -coefficient * inertial_mass * velocity
