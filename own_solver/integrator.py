"""Velocity Verlet (kick–drift–kick), translational and rotational, and global damping.

One step from t to t + dt (lecture, "Explicit: Velocity Verlet"; spheres have isotropic inertia,
so ω obeys I dω/dt = T like v obeys m dv/dt = F):

    v(t + dt/2) = v(t) + a(t) dt/2                  half kick
    x(t + dt)   = x(t) + v(t + dt/2) dt             drift
    a(t + dt)   = F(x(t + dt), ...)/m               forces
    v(t + dt)   = v(t + dt/2) + a(t + dt) dt/2      half kick

so positions, velocities and forces are all known at the same time t + dt. Forces that depend on
velocity (dashpots, global damping) need v(t + dt) before it exists; they use the second-order
estimate v(t + dt/2) + a(t) dt/2 (:func:`predicted_velocity`), whose error is O(dt²) — using the
half-step velocity instead would shift every dashpot by a(t) dt/2, an O(ζ ω dt) error in e.
"""

from __future__ import annotations

import numpy as np


def half_kick(velocity, acceleration, dt):
    """v + a dt/2."""
    return velocity + (0.5 * dt) * acceleration


def drift(position, velocity, dt):
    """x + v dt."""
    return position + dt * velocity


def predicted_velocity(velocity_half, acceleration, dt):
    """v(t + dt) ≈ v(t + dt/2) + a(t) dt/2 (second order in dt)."""
    return velocity_half + (0.5 * dt) * acceleration


def acceleration(force, inertial_mass, fixed):
    """a = F/m (0 for fixed spheres); the same with torque and moment of inertia."""
    return np.where(fixed[:, None], 0.0, force / inertial_mass[:, None])


def local_damping(unbalanced, velocity, alpha):
    """Cundall's local non-viscous damping F_d = −α |F| sign(v), per component (PFC; O'Sullivan
    2011 §3.9). It removes a fraction of the work of the unbalanced force without the frequency
    dependence of a dashpot: an oscillator loses √((1−α)/(1+α)) of its amplitude per half cycle.
    Componentwise, so it depends on the axes (not objective)."""
    return -alpha * np.abs(unbalanced) * np.sign(velocity)


def viscous_damping(velocity, inertial_mass, coefficient):
    """F_d = −c m v (and −c I ω): a background viscous drag, c in 1/s."""
    return -coefficient * inertial_mass[:, None] * velocity
