"""Vectors and contact geometry, elementwise (:mod:`own_solver.elementwise`).

A vector is a triple of components ``(x, y, z)``, each a float or an array with one entry per
contact or bond: the numpy path passes columns of (M, 3) arrays (:func:`columns`), the compiled
path floats. ``rows`` stacks a triple back into an (M, 3) array.

Convention: the contact normal n points from sphere i to its partner p (sphere j or a wall).
Overlap δ = R_i + R_j − |x_j − x_i| (sphere–sphere) or R_i − h (sphere–wall, h the centre's
height above the plane); the gap is −δ.
"""

from __future__ import annotations

import numpy as np

from .elementwise import safe_divisor


def columns(array):
    """An (M, 3) array (or a 3-vector) as the triple of its columns."""
    array = np.asarray(array)
    return array[..., 0], array[..., 1], array[..., 2]


def rows(vector):
    """A triple of (M,) components as an (M, 3) array."""
    return np.stack(np.broadcast_arrays(*vector), axis=-1)


def dot(a, b):
    """a·b."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    """a × b."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def subtract(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def scale(a, s):
    """s a."""
    return (a[0] * s, a[1] * s, a[2] * s)


def norm(a):
    """|a|."""
    return np.sqrt(dot(a, a))


def divide(a, s):
    """a / s (componentwise division, not a product with 1/s: the rounding is the quotient's)."""
    return (a[0] / s, a[1] / s, a[2] / s)


def sphere_pair(separation, radius_i, radius_p):
    """(normal n = d/|d|, centre distance |d|, gap |d| − R_i − R_p) of two spheres whose centres
    are d = x_p − x_i apart."""
    distance = norm(separation)
    return divide(separation, distance), distance, distance - radius_i - radius_p


def sphere_wall(position, radius, wall_point, wall_normal):
    """(normal n = −wall normal, from the sphere into the wall; height h of the centre above the
    plane; gap h − R) of a sphere and a plane through ``wall_point`` whose unit normal points
    towards the sphere."""
    height = dot(subtract(position, wall_point), wall_normal)
    return ((-wall_normal[0], -wall_normal[1], -wall_normal[2]), height, height - radius)


def tangential_part(vector, normal):
    """v − (v·n) n, the component in the tangent plane of the unit normal n."""
    along = dot(vector, normal)
    return (vector[0] - along * normal[0], vector[1] - along * normal[1],
            vector[2] - along * normal[2])


def contact_point_velocity(velocity_i, spin_i, velocity_p, spin_p, lever_i, lever_p, normal):
    """Velocity of p's surface relative to i's at the contact point:
    v_p − v_i − (ℓ_i ω_i + ℓ_p ω_p) × n (levers from the centres; a wall's is 0)."""
    lever = add(scale(spin_i, lever_i), scale(spin_p, lever_p))
    turn = cross(lever, normal)
    return (velocity_p[0] - velocity_i[0] - turn[0], velocity_p[1] - velocity_i[1] - turn[1],
            velocity_p[2] - velocity_i[2] - turn[2])


def cos_sin(angle):
    """(cos t, sin t). Compiled, small angles (|t| < 0.01, what a contact turns by in a step)
    take Taylor polynomials that agree with libm to rounding (own_solver._fast_kernel)."""
    return np.cos(angle), np.sin(angle)


def rotate_with_contact(vector, previous_normal, normal, twist_angle):
    """Carry a tangent-plane vector (spring force, moment) from the previous contact frame into
    the current one.

    First the smallest rotation taking n_old to n (axis n_old × n; Rodrigues with
    (1 − cos)/sin² = 1/(1 + cos), so no division by a vanishing sine), then a rotation by
    ``twist_angle`` about n (the pair's mean spin about the normal over the step,
    ½(ω_i + ω_p)·n dt), then the normal component that round-off leaves is removed. A rigid
    rotation of the pair thus rotates the stored vector with it (objectivity), as in YADE's
    ScGeom; the plain "project and rescale" of LIGGGHTS/LAMMPS misses the twist part.
    """
    axis = cross(previous_normal, normal)
    cosine = dot(previous_normal, normal)
    turned = cross(axis, vector)
    along = dot(axis, vector) / (1.0 + cosine)
    rotated = (vector[0] * cosine + turned[0] + axis[0] * along,
               vector[1] * cosine + turned[1] + axis[1] * along,
               vector[2] * cosine + turned[2] + axis[2] * along)
    cos_t, sin_t = cos_sin(twist_angle)
    swirl = cross(normal, rotated)
    lift = dot(normal, rotated) * (1.0 - cos_t)
    twisted = (rotated[0] * cos_t + swirl[0] * sin_t + normal[0] * lift,
               rotated[1] * cos_t + swirl[1] * sin_t + normal[1] * lift,
               rotated[2] * cos_t + swirl[2] * sin_t + normal[2] * lift)
    return tangential_part(twisted, normal)


def project_keeping_length(vector, normal):
    """The vector projected onto the tangent plane of n and scaled back to its length (the frame
    update of LAMMPS's granular history; zero if nothing is left in the plane)."""
    projected = tangential_part(vector, normal)
    kept = np.sqrt(dot(vector, vector))
    left = np.sqrt(dot(projected, projected))
    return scale(projected, kept / safe_divisor(left))


def rotate_small_angle(vector, previous_normal, normal, twist_angle):
    """YADE's ScGeom::rotate: v ← v − v × (n_old × n), then v ← v − v × (θ_twist n_old), the
    first-order rotation, which neither keeps the length nor re-projects onto the plane."""
    tilted = subtract(vector, cross(vector, cross(previous_normal, normal)))
    return subtract(tilted, cross(tilted, scale(previous_normal, twist_angle)))
