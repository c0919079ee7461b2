"""Applied external forces: a direction times a magnitude piecewise linear in time."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LoadTable:
    """L loads: sphere (L,), unit direction (L, 3), breakpoints padded to K columns.

    Row l uses its first ``count[l]`` breakpoints; padding times are +inf so they never count.
    """

    sphere: np.ndarray
    direction: np.ndarray
    times_s: np.ndarray
    forces_N: np.ndarray
    count: np.ndarray


def load_table(loads) -> LoadTable:
    """Collect :class:`own_solver.Load` objects; directions are normalised here."""
    size = max((len(load.times_s) for load in loads), default=1)
    times = np.full((len(loads), size), np.inf)
    forces = np.zeros((len(loads), size))
    for row, load in enumerate(loads):
        times[row, : len(load.times_s)] = load.times_s
        forces[row, : len(load.forces_N)] = load.forces_N
        forces[row, len(load.forces_N) :] = load.forces_N[-1]
    direction = np.array([load.direction for load in loads], dtype=np.float64).reshape(-1, 3)
    direction /= np.linalg.norm(direction, axis=1, keepdims=True) if len(loads) else 1.0
    return LoadTable(
        sphere=np.array([load.sphere for load in loads], dtype=np.int64),
        direction=direction,
        times_s=times,
        forces_N=forces,
        count=np.array([len(load.times_s) for load in loads], dtype=np.int64),
    )


def piecewise_linear(times, forces, count, t):
    """F(t) of one load from its first ``count`` breakpoints (t_k, F_k), t_k increasing: the
    first value before them, linear between them, the last segment extended after them (so a
    final ramp keeps ramping); a single breakpoint is a constant force.

    Written with scalars and a loop, so it is one function for every caller: the numpy path
    (:func:`load_magnitudes`), the compiled path (which compiles it), the workbench's scenario and
    plots, and :func:`hinge_terms` (the form the engines' input languages take).
    """
    passed = 0  # breakpoints at or before t
    for k in range(count):
        if times[k] <= t:
            passed += 1
    if passed == 0:
        return forces[0]
    upper = min(max(passed, 1), max(count - 1, 1))  # segment [upper − 1, upper]
    upper = min(upper, count - 1)
    lower = max(upper - 1, 0)
    t0, t1 = times[lower], times[upper]
    f0, f1 = forces[lower], forces[upper]
    slope = (f1 - f0) / (t1 - t0) if upper > lower else 0.0
    return f0 + slope * (t - t0)


def hinge_terms(times, forces):
    """:func:`piecewise_linear` as a sum of hinges, the form an input language without ``if``
    takes (LIGGGHTS and LAMMPS equal-style variables, the YADE driver):

        F(t) = F_0 + Σ_k Δs_k (t − t_k) [t > t_k],   Δs_k = s_{k+1} − s_k, s_0 = 0,

    s_{k+1} = (F_{k+1} − F_k)/(t_{k+1} − t_k) the slope of segment k. Returns (F_0, ((Δs_k, t_k),
    ...)) with the zero changes left out. The last segment has no hinge at its end, so it is
    extended, and nothing changes before t_0 — the same function as piecewise_linear.
    """
    times = [float(t) for t in times]
    forces = [float(f) for f in forces]
    hinges = []
    previous = 0.0
    for k in range(1, len(times)):
        slope = (forces[k] - forces[k - 1]) / (times[k] - times[k - 1])
        if slope - previous != 0.0:
            hinges.append((slope - previous, times[k - 1]))
        previous = slope
    return forces[0], tuple(hinges)


def load_magnitudes(table: LoadTable, t: float):
    """F_l(t) of every load (:func:`piecewise_linear` row by row: loads are few)."""
    return np.array([piecewise_linear(table.times_s[row], table.forces_N[row],
                                      int(table.count[row]), t)
                     for row in range(table.sphere.size)], dtype=np.float64)


def load_forces(table: LoadTable, t: float, n_spheres: int):
    """(N, 3) applied forces at time t (loads on the same sphere add)."""
    vectors = load_magnitudes(table, t)[:, None] * table.direction
    out = np.zeros((n_spheres, 3))
    for axis in range(3):
        out[:, axis] = np.bincount(table.sphere, weights=vectors[:, axis], minlength=n_spheres)
    return out
