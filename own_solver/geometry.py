"""Vector helpers and contact geometry over (M, 3) arrays.

Convention: the contact normal n points from sphere i to its partner p (sphere j or a wall).
Overlap δ = R_i + R_j − |x_j − x_i| (sphere–sphere) or R_i − h (sphere–wall, h the centre's
height above the plane); the gap is −δ.
"""

from __future__ import annotations

import numpy as np


def dot(a, b):
    """Row-wise a·b of (M, 3) arrays."""
    return np.einsum("ij,ij->i", a, b)


def cross(a, b):
    """Row-wise a × b of (M, 3) arrays (written out: np.cross is slow on small arrays)."""
    out = np.empty(a.shape if a.shape == b.shape else np.broadcast_shapes(a.shape, b.shape))
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def norm(a):
    """Row-wise |a|."""
    return np.sqrt(dot(a, a))


def tangential_part(vector, normal):
    """v − (v·n) n, the component in the tangent plane of n."""
    return vector - dot(vector, normal)[:, None] * normal


def sphere_pair_geometry(position, radius, i, j):
    """Normal n = (x_j − x_i)/d, centre distance d, gap d − R_i − R_j for pairs (i, j)."""
    separation = position[j] - position[i]
    distance = norm(separation)
    normal = separation / distance[:, None]
    return normal, distance, distance - radius[i] - radius[j]


def sphere_wall_geometry(position, radius, i, wall_point, wall_normal):
    """For sphere i against a plane (point, unit normal towards the sphere): contact normal
    n = −wall_normal (from the sphere into the wall), height h of the centre, gap h − R_i."""
    height = dot(position[i] - wall_point, wall_normal)
    return -wall_normal, height, height - radius[i]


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
    rotated = (
        vector * cosine[:, None]
        + cross(axis, vector)
        + axis * (dot(axis, vector) / (1.0 + cosine))[:, None]
    )
    cos_t, sin_t = np.cos(twist_angle), np.sin(twist_angle)
    twisted = (
        rotated * cos_t[:, None]
        + cross(normal, rotated) * sin_t[:, None]
        + normal * (dot(normal, rotated) * (1.0 - cos_t))[:, None]
    )
    return tangential_part(twisted, normal)
