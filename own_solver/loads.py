"""Applied external forces, piecewise linear in time, as padded arrays (vectorised over loads)."""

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


def load_magnitudes(table: LoadTable, t: float):
    """F_l(t): linear between breakpoints, the first value before them, and the last segment
    extended linearly after them (a single breakpoint is a constant force)."""
    rows = np.arange(table.sphere.size)
    passed = np.sum(table.times_s <= t, axis=1)  # breakpoints at or before t
    upper = np.clip(passed, 1, np.maximum(table.count - 1, 1))  # segment [upper − 1, upper]
    upper = np.minimum(upper, table.count - 1)
    lower = np.maximum(upper - 1, 0)
    t0, t1 = table.times_s[rows, lower], table.times_s[rows, upper]
    f0, f1 = table.forces_N[rows, lower], table.forces_N[rows, upper]
    with np.errstate(invalid="ignore"):
        slope = np.where(upper > lower, (f1 - f0) / np.where(upper > lower, t1 - t0, 1.0), 0.0)
    value = f0 + slope * (t - t0)
    return np.where(passed == 0, table.forces_N[:, 0], value)


def load_forces(table: LoadTable, t: float, n_spheres: int):
    """(N, 3) applied forces at time t (loads on the same sphere add)."""
    vectors = load_magnitudes(table, t)[:, None] * table.direction
    out = np.zeros((n_spheres, 3))
    for axis in range(3):
        out[:, axis] = np.bincount(table.sphere, weights=vectors[:, axis], minlength=n_spheres)
    return out
