"""Observables from the trajectory tables: the same pure functions for every engine.

Everything here is computed from the ``particles`` table (positions, velocities, contact-only
forces at ``t_s``) and the ``bonds`` table, never from an engine's own contact bookkeeping, so
that the definition of an observable is identical for every engine. Output rows are treated as
samples of continuous curves; instants between rows are found by linear interpolation.

Definitions:

* overlap with a wall through p with unit normal n (pointing to the sphere's side):
  δ = R − (x − p)·n; its rate from the velocity: dδ/dt = −v·n;
* overlap of a sphere pair: δ = R₁ + R₂ − |x₁ − x₂|; unit normal n̂ = (x₁ − x₂)/|x₁ − x₂|;
  rate dδ/dt = −(v₁ − v₂)·n̂;
* normal force: wall, F·n of the sphere; pair, (F₁ − F₂)·n̂ / 2 (the mean of the two spheres'
  contact forces along the line of centres; repulsive positive). Forces in the table are contact
  and bond forces only (docs/contracts.md), so this is the contact force while the spheres touch;
* a zero crossing of a sampled series y is the linear interpolation between the two rows that
  bracket the sign change: rising where y_i ≤ 0 < y_{i+1}, falling where y_i > 0 ≥ y_{i+1};
* a contact is the interval from a rising to the next falling crossing of the overlap; a series
  that starts in contact (δ > 0 in the first row and increasing) starts at the linear
  extrapolation of its first two rows back to δ = 0;
* the value of a velocity at the start (end) of a contact is extrapolated linearly from the
  two rows before (after) it, where the motion is free (:func:`value_outside`);
* a peak is the largest sample in an interval, refined by the parabola through it and its two
  neighbours (exact for a locally quadratic curve; error O(h³) otherwise);
* a linear fit is least squares of y = slope·t + intercept over the rows with t0 ≤ t ≤ t1;
* the first break is the earliest ``t_s`` at which a bond row has ``intact`` false.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

POSITION = ["x_m", "y_m", "z_m"]
VELOCITY = ["vx_m_s", "vy_m_s", "vz_m_s"]
ANGULAR_VELOCITY = ["wx_rad_s", "wy_rad_s", "wz_rad_s"]
FORCE = ["fx_N", "fy_N", "fz_N"]


@dataclass(frozen=True)
class NormalSeries:
    """Sampled contact kinematics along one contact normal."""

    t_s: np.ndarray
    overlap_m: np.ndarray
    overlap_rate_m_s: np.ndarray
    normal_force_N: np.ndarray


@dataclass(frozen=True)
class LinearFit:
    slope: float
    intercept: float
    rms_residual: float
    n_points: int


def sphere_rows(particles: pd.DataFrame, sphere_id: int) -> pd.DataFrame:
    """The rows of one sphere, sorted by time (duplicate times keep the last row)."""
    rows = particles[particles["id"] == sphere_id].sort_values("t_s", kind="stable")
    rows = rows.drop_duplicates("t_s", keep="last")
    if rows.empty:
        raise KeyError(f"sphere {sphere_id} has no rows in the particles table")
    return rows.reset_index(drop=True)


def _unit(vector) -> np.ndarray:
    v = np.asarray(vector, dtype=float)
    return v / np.linalg.norm(v)


def wall_series(particles: pd.DataFrame, sphere_id: int, radius_m: float, wall_point_m,
                wall_normal) -> NormalSeries:
    """Overlap δ = R − (x − p)·n of a sphere with a plane, its rate −v·n and the force F·n."""
    rows = sphere_rows(particles, sphere_id)
    n = _unit(wall_normal)
    x = rows[POSITION].to_numpy() - np.asarray(wall_point_m, dtype=float)
    return NormalSeries(t_s=rows["t_s"].to_numpy(),
                        overlap_m=radius_m - x @ n,
                        overlap_rate_m_s=-(rows[VELOCITY].to_numpy() @ n),
                        normal_force_N=rows[FORCE].to_numpy() @ n)


def pair_series(particles: pd.DataFrame, id_1: int, id_2: int, radius_1_m: float,
                radius_2_m: float) -> NormalSeries:
    """Overlap δ = R₁ + R₂ − |x₁ − x₂|, its rate −(v₁ − v₂)·n̂ and the normal force
    (F₁ − F₂)·n̂/2, with n̂ = (x₁ − x₂)/|x₁ − x₂|, on the times both spheres have rows."""
    a, b = sphere_rows(particles, id_1), sphere_rows(particles, id_2)
    both = a.merge(b, on="t_s", suffixes=("_1", "_2"))
    d = both[[c + "_1" for c in POSITION]].to_numpy() - both[[c + "_2" for c in POSITION]]\
        .to_numpy()
    dist = np.linalg.norm(d, axis=1)
    n = d / dist[:, None]
    dv = both[[c + "_1" for c in VELOCITY]].to_numpy() - both[[c + "_2" for c in VELOCITY]]\
        .to_numpy()
    df = both[[c + "_1" for c in FORCE]].to_numpy() - both[[c + "_2" for c in FORCE]].to_numpy()
    return NormalSeries(t_s=both["t_s"].to_numpy(),
                        overlap_m=radius_1_m + radius_2_m - dist,
                        overlap_rate_m_s=-np.einsum("ij,ij->i", dv, n),
                        normal_force_N=0.5 * np.einsum("ij,ij->i", df, n))


def zero_crossings(t, y) -> tuple[np.ndarray, np.ndarray]:
    """(rising, falling) zero-crossing times of the sampled series, linearly interpolated."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    y0, y1 = y[:-1], y[1:]
    up = np.flatnonzero((y0 <= 0.0) & (y1 > 0.0))
    down = np.flatnonzero((y0 > 0.0) & (y1 <= 0.0))

    def at(idx):
        return t[idx] + (0.0 - y[idx]) * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])

    return at(up), at(down)


def contact_interval(t, overlap, occurrence: int = 0) -> tuple[float, float]:
    """(start, end) of the ``occurrence``-th contact (0 = first); NaN where not found."""
    t, overlap = np.asarray(t, dtype=float), np.asarray(overlap, dtype=float)
    if len(t) < 2:
        return math.nan, math.nan
    up, down = zero_crossings(t, overlap)
    starts = list(up)
    if overlap[0] > 0.0:  # already in contact in the first row
        if overlap[1] > overlap[0]:
            t0 = t[0] - overlap[0] * (t[1] - t[0]) / (overlap[1] - overlap[0])
        else:
            t0 = t[0]
        starts.insert(0, t0)
    if occurrence >= len(starts):
        return math.nan, math.nan
    start = starts[occurrence]
    later = down[down > start]
    end = float(later[0]) if len(later) else math.nan
    return float(start), end


def value_at(t, y, t_at: float) -> float:
    """y linearly interpolated at ``t_at``; NaN outside the sampled range or for NaN t_at."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    if not math.isfinite(t_at) or len(t) == 0 or t_at < t[0] or t_at > t[-1]:
        return math.nan
    return float(np.interp(t_at, t, y))


def value_outside(t, y, t_at: float, side: str) -> float:
    """y at ``t_at`` extrapolated linearly from the two rows on one ``side`` of it
    (``before``: the last two rows with t ≤ t_at; ``after``: the first two with t ≥ t_at).

    Used for the speeds at the start and end of a contact: outside the contact the motion is
    free flight (velocity linear in time, so the extrapolation is exact), while interpolating
    across the instant would mix in the contact force of the part of the step in contact. A row
    exactly at ``t_at`` is returned as is; with a single row on that side, its value.
    """
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    if not math.isfinite(t_at):
        return math.nan
    if side == "before":
        idx = np.flatnonzero(t <= t_at)[-2:]
    elif side == "after":
        idx = np.flatnonzero(t >= t_at)[:2]
    else:
        raise ValueError(f"side must be 'before' or 'after', got {side!r}")
    if len(idx) == 0:
        return math.nan
    near = idx[-1] if side == "before" else idx[0]
    if len(idx) == 1 or t[near] == t_at:
        return float(y[near])
    (ta, tb), (ya, yb) = t[idx], y[idx]
    return float(ya + (yb - ya) * (t_at - ta) / (tb - ta))


def peak(t, y, t0: float = -math.inf, t1: float = math.inf) -> tuple[float, float]:
    """(time, value) of the maximum of y over t0 ≤ t ≤ t1, refined by the parabola through the
    largest sample and its neighbours when it is an interior, concave maximum."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    inside = np.flatnonzero((t >= t0) & (t <= t1))
    if len(inside) == 0:
        return math.nan, math.nan
    k = inside[np.argmax(y[inside])]
    if k == inside[0] or k == inside[-1]:
        return float(t[k]), float(y[k])
    (ta, tb, tc), (ya, yb, yc) = t[k - 1:k + 2], y[k - 1:k + 2]
    # Parabola through three points (divided differences).
    d1, d2 = (yb - ya) / (tb - ta), (yc - yb) / (tc - tb)
    curv = (d2 - d1) / (tc - ta)
    if not curv < 0.0:
        return float(tb), float(yb)
    slope_b = d1 + curv * (tb - ta)  # derivative of the parabola at tb
    tv = tb - slope_b / (2.0 * curv)
    if not ta <= tv <= tc:
        return float(tb), float(yb)
    return float(tv), float(yb - slope_b**2 / (4.0 * curv))


def linear_fit(t, y, t0: float = -math.inf, t1: float = math.inf) -> LinearFit:
    """Least-squares line y = slope·t + intercept over t0 ≤ t ≤ t1 (NaN with fewer than 3 rows)."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    sel = (t >= t0) & (t <= t1) & np.isfinite(y)
    n = int(sel.sum())
    if n < 3:
        return LinearFit(math.nan, math.nan, math.nan, n)
    ts, ys = t[sel], y[sel]
    tm = ts.mean()
    slope, intercept = np.polyfit(ts - tm, ys, 1)
    resid = ys - (slope * (ts - tm) + intercept)
    return LinearFit(float(slope), float(intercept - slope * tm),
                     float(np.sqrt(np.mean(resid**2))), n)


def along(rows: pd.DataFrame, columns: list[str], direction) -> np.ndarray:
    """The projection of a vector column triple on a direction, per row."""
    return rows[columns].to_numpy() @ _unit(direction)


def displacement(particles: pd.DataFrame, sphere_id: int, t_at: float, direction) -> float:
    """(x(t_at) − x(first row))·d̂ of one sphere, x interpolated linearly at t_at."""
    rows = sphere_rows(particles, sphere_id)
    s = along(rows, POSITION, direction)
    return value_at(rows["t_s"].to_numpy(), s, t_at) - float(s[0])


def first_break(bonds: pd.DataFrame) -> tuple[float, list[tuple[int, int]]]:
    """(time, bonds broken then) of the first break: the earliest ``t_s`` with a row
    ``intact`` false, and every bond (i, j) with i < j that is not intact at that time.
    (NaN, []) when no bond breaks."""
    if bonds is None or bonds.empty:
        return math.nan, []
    broken = bonds[~bonds["intact"].astype(bool)]
    if broken.empty:
        return math.nan, []
    t_break = float(broken["t_s"].min())
    now = broken[broken["t_s"] == t_break]
    pairs = sorted({(int(min(i, j)), int(max(i, j))) for i, j in zip(now["i"], now["j"],
                                                                        strict=True)})
    return t_break, pairs
