"""Curve agreement between engines: force–, overlap– and velocity–time of one sphere.

For each (case, variant) and each ordered pair of engines (A, reference B) whose runs are ``ok``,
the time series of the *sphere of interest* are read from each run directory's
``particles.parquet`` and compared on a common time base:

* the sphere, its wall or partner and the directions are the case's declared *focus* of the
  variant (``summary.json`` ``cases``, :class:`comparisons.declarations.Focus`; the default is
  ``workbench.cases.base.default_focus``). A direction along a coordinate axis uses that column
  (``fz_N``, ``vz_m_s``), any other the projection (``fn_N``, ``vn_m_s``);
* the overlap comes from positions and the scenario's geometry (``scenario.json``):
  δ = R − (x − p)·n for a wall through p with normal n, δ = R₁ + R₂ − |x₁ − x₂| for a partner,
  clipped at 0 (the free flight before and after is kinematics, not contact).

A focus declared not comparable (e.g. the many-sphere ``settling`` case: one sphere's path in a
chaotic bed diverges between engines from round-off on, while the bed's statistics agree) gets
``not-comparable`` curve rows with the declared reason.

Error measure (document of record). Both series are linearly interpolated onto a uniform grid
spanning the *overlap* of the two time ranges, with as many points as the denser series has there
(at most :data:`MAX_POINTS`). With a the engine's and b the reference engine's samples::

    L2 error        e_L2  = sqrt(mean((a − b)²)) / sqrt(mean(b²))   (the Check's rel_error)
    max-norm error  e_max = max|a − b| / max|b|                      (in the reason)

The Check row: ``value`` = max|a|, ``reference`` = max|b|, ``abs_error`` = max|a − b|,
``rel_error`` = e_L2, ``tolerance_kind`` = ``rel``; ``pass`` when e_L2 is below the tolerance
(:data:`CURVE_TOLERANCES`, 1 % unless a curve says otherwise).

Why the L2 error decides: a contact force jumps where the contact starts (a dashpot engages at
full speed), and an engine that integrates that first step differently (own_solver weights the
dashpot impulse of the step that crosses the surface exactly; LIGGGHTS, LAMMPS and YADE do
not) differs from the others in that one sample only — 2.8 % of F_max in one of 400 samples of
a clamped Hertz drop while the curves otherwise agree to 1e-4. The max-norm measures where a
sample falls relative to a discontinuity; the L2 error measures whether two curves agree, as
the normalised integral errors of the DEM benchmarks do (Kratos: L1 over the reference,
docs/theory.md#published-agreement-and-tolerances). The max-norm is still reported.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

from own_solver import strict_json

from .declarations import Focus, declarations_of
from .pairwise import ENGINE_PREFIX, check_row, group_runs

#: Tolerances as data: curve kind -> tolerance on the max-norm error (relative).
CURVE_TOLERANCES: dict[str, float] = {"default": 0.01, "force": 0.01, "overlap": 0.01,
                                      "velocity": 0.01, "displacement": 0.01}
MAX_POINTS = 20000
SCENARIO_FILE = "scenario.json"
_AXES = "xyz"


# --- reading run directories --------------------------------------------------------------
def resolve_run_dir(run: Mapping[str, Any], out_dir: Path | None = None) -> Path | None:
    """The run's directory: ``out_dir/runs/<name>`` first (a results folder that was moved
    still works), then the recorded path as written."""
    recorded = run.get("run_dir")
    if not recorded:
        return None
    recorded = Path(recorded)
    candidates = []
    if out_dir is not None:
        candidates += [Path(out_dir) / "runs" / recorded.name, Path(out_dir) / recorded]
    candidates.append(recorded)
    for c in candidates:
        if c.is_dir():
            return c
    return None


def read_scenario(run_dir: Path | None) -> dict[str, Any] | None:
    """The run's scenario as a plain dict ("inf" strings turned into float inf), or None."""
    if run_dir is None:
        return None
    path = Path(run_dir) / SCENARIO_FILE
    try:
        return _decode(json.loads(path.read_text()))
    except (OSError, ValueError):
        return None


def read_table(run_dir: Path | None, name: str) -> pd.DataFrame | None:
    """``<name>.parquet`` of a run directory, or None when missing, unreadable or empty."""
    if run_dir is None:
        return None
    path = Path(run_dir) / f"{name}.parquet"
    try:
        df = pq.read_table(path).to_pandas()
    except (OSError, ValueError, ImportError):
        return None
    return df if len(df) else None


def _decode(obj: Any) -> Any:
    return strict_json.decode(obj)


# --- geometry of the scenario -------------------------------------------------------------
def _unit(v: Iterable[float]) -> np.ndarray:
    v = np.asarray(list(v), dtype=float)
    n = float(np.linalg.norm(v))
    return v / n if n > 0 else np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class Geometry:
    """What the curves of one run are measured along: the case's declared focus, with the
    focus sphere, its wall or partner from the run's scenario."""

    focus: Focus
    sphere: dict[str, Any]
    wall: dict[str, Any] | None = None
    partner: dict[str, Any] | None = None

    @property
    def force_dir(self) -> np.ndarray:
        return _unit(self.focus.force_direction)

    @property
    def velocity_dir(self) -> np.ndarray:
        return _unit(self.focus.velocity_direction)


def focus_geometry(scenario: Mapping[str, Any], focus: Focus) -> Geometry | None:
    """The focus in the scenario's terms, or None when its sphere is not in the scenario."""
    by_id = {s["id"]: s for s in scenario["spheres"]}
    sphere = by_id.get(focus.sphere_id)
    if sphere is None:
        return None
    wall = next((w for w in scenario.get("walls") or () if w.get("id") == focus.wall_id), None) \
        if focus.wall_id is not None else None
    partner = by_id.get(focus.partner_id) if focus.partner_id is not None else None
    return Geometry(focus, sphere, wall, partner)


def _axis(direction: np.ndarray) -> int | None:
    k = int(np.argmax(np.abs(direction)))
    return k if abs(abs(direction[k]) - 1.0) < 1e-12 else None


def _component(df: pd.DataFrame, prefix: str, suffix: str, direction: np.ndarray
               ) -> tuple[str, np.ndarray]:
    k = _axis(direction)
    if k is not None:
        col = f"{prefix}{_AXES[k]}_{suffix}"
        return col, df[col].to_numpy(dtype=float)
    cols = [f"{prefix}{a}_{suffix}" for a in _AXES]
    return f"{prefix}n_{suffix}", df[cols].to_numpy(dtype=float) @ direction


def overlap_series(particles: pd.DataFrame, geom: Geometry) -> np.ndarray | None:
    """δ(t) of the sphere of interest against its wall or partner, clipped at 0, or None."""
    s = particles[particles["id"] == geom.sphere["id"]].sort_values("t_s")
    x = s[["x_m", "y_m", "z_m"]].to_numpy(dtype=float)
    r = float(geom.sphere["radius_m"])
    if geom.wall is not None:
        n = _unit(geom.wall["normal"])
        delta = r - (x - np.asarray(geom.wall["point_m"], float)) @ n
    elif geom.partner is not None:
        p = particles[particles["id"] == geom.partner["id"]].sort_values("t_s")
        if len(p) != len(s) or not np.allclose(p["t_s"].to_numpy(), s["t_s"].to_numpy()):
            return None
        xp = p[["x_m", "y_m", "z_m"]].to_numpy(dtype=float)
        delta = r + float(geom.partner["radius_m"]) - np.linalg.norm(x - xp, axis=1)
    else:
        return None
    return np.clip(delta, 0.0, None)


@dataclass(frozen=True)
class Series:
    name: str        # observable name, e.g. "curve:fz_N(t)"
    kind: str        # force | overlap | velocity
    unit: str
    t: np.ndarray
    y: np.ndarray


def run_series(particles: pd.DataFrame, scenario: Mapping[str, Any],
               focus: Focus) -> list[Series]:
    """The force–, overlap– and velocity– (or displacement–) time series of the focus."""
    geom = focus_geometry(scenario, focus)
    if geom is None:
        return []
    s = particles[particles["id"] == geom.sphere["id"]].sort_values("t_s")
    if len(s) == 0:
        return []
    t = s["t_s"].to_numpy(dtype=float)
    out = []
    col, f = _component(s, "f", "N", geom.force_dir)
    out.append(Series(f"curve:{col}(t)", "force", "N", t, f))
    delta = overlap_series(particles, geom)
    if delta is not None:
        out.append(Series("curve:overlap_m(t)", "overlap", "m", t, delta))
    if focus.quantity == "displacement":
        # Quasi-static (Cundall-damped) runs: the residual velocities are tiny and set by how
        # each engine applies the damping within a step, so the displacement is the curve
        # that carries the physics.
        k = _axis(geom.velocity_dir)
        x = s[["x_m", "y_m", "z_m"]].to_numpy(dtype=float)
        u = (x - x[0]) @ geom.velocity_dir
        name = f"curve:u{_AXES[k]}_m(t)" if k is not None else "curve:un_m(t)"
        out.append(Series(name, "displacement", "m", t, u))
        return out
    col, v = _component(s, "v", "m_s", geom.velocity_dir)
    out.append(Series(f"curve:{col}(t)", "velocity", "m/s", t, v))
    return out


# --- comparing two curves -----------------------------------------------------------------
@dataclass(frozen=True)
class CurveError:
    t0: float
    t1: float
    n_points: int
    max_abs_a: float
    max_abs_b: float
    max_abs_diff: float
    max_norm: float | None   # max|a-b| / max|b|
    l2_norm: float | None    # ||a-b||_2 / ||b||_2


def curve_error(ta: np.ndarray, a: np.ndarray, tb: np.ndarray, b: np.ndarray,
                max_points: int = MAX_POINTS) -> CurveError | None:
    """Normalised errors of curve a against reference b on the overlap of their time ranges
    (linear interpolation onto a uniform grid); None when the ranges do not overlap."""
    ta, a, tb, b = (np.asarray(v, dtype=float) for v in (ta, a, tb, b))
    ia, ib = np.argsort(ta, kind="stable"), np.argsort(tb, kind="stable")
    ta, a, tb, b = ta[ia], a[ia], tb[ib], b[ib]
    t0, t1 = max(ta[0], tb[0]), min(ta[-1], tb[-1])
    if not t1 > t0:
        return None
    n = max(int(np.count_nonzero((ta >= t0) & (ta <= t1))),
            int(np.count_nonzero((tb >= t0) & (tb <= t1))), 2)
    grid = np.linspace(t0, t1, min(n, max_points))
    ya, yb = np.interp(grid, ta, a), np.interp(grid, tb, b)
    diff = ya - yb
    max_b = float(np.max(np.abs(yb)))
    rms_b = float(np.sqrt(np.mean(yb * yb)))
    max_diff = float(np.max(np.abs(diff)))
    return CurveError(t0=float(t0), t1=float(t1), n_points=len(grid),
                      max_abs_a=float(np.max(np.abs(ya))), max_abs_b=max_b,
                      max_abs_diff=max_diff,
                      max_norm=max_diff / max_b if max_b > 0 else None,
                      l2_norm=float(np.sqrt(np.mean(diff * diff))) / rms_b if rms_b > 0
                      else None)


def _tolerance(kind: str, tolerances: Mapping[str, float]) -> float:
    return float(tolerances.get(kind, tolerances.get("default", CURVE_TOLERANCES["default"])))


def load_run_series(run: Mapping[str, Any], out_dir: Path | None, focus: Focus
                    ) -> tuple[list[Series], str]:
    """(series of the focus, "") or ([], why not)."""
    run_dir = resolve_run_dir(run, out_dir)
    if run_dir is None:
        return [], f"{run['engine']}: run directory {run.get('run_dir')!r} not found"
    scenario = read_scenario(run_dir)
    if scenario is None:
        return [], f"{run['engine']}: no readable {SCENARIO_FILE} in {run_dir.name}"
    particles = read_table(run_dir, "particles")
    if particles is None:
        return [], f"{run['engine']}: no particles.parquet rows in {run_dir.name}"
    return run_series(particles, scenario, focus), ""


def first_break_time(run: Mapping[str, Any], out_dir: Path | None) -> float:
    """The time of the first broken bond in the run's bonds table; inf when none broke."""
    run_dir = resolve_run_dir(run, out_dir)
    bonds = read_table(run_dir, "bonds") if run_dir is not None else None
    if bonds is None or "intact" not in bonds or bonds["intact"].all():
        return math.inf
    return float(bonds.loc[~bonds["intact"].astype(bool), "t_s"].min())


def curve_checks(summary: Mapping[str, Any], out_dir: Path | None, *,
                 tolerances: Mapping[str, float] = CURVE_TOLERANCES) -> list[dict[str, Any]]:
    """Check rows ``curve:<column>(t)`` for every (case, variant, engine, reference engine)
    whose case declares a focus for the variant (summary ``cases``)."""
    rows: list[dict[str, Any]] = []
    cache: dict[int, tuple[list[Series], str]] = {}
    declared = declarations_of(summary)
    breaks: dict[int, float] = {}
    focus_of: dict[int, Focus] = {}

    def series_of(run):
        if id(run) not in cache:
            cache[id(run)] = (load_run_series(run, out_dir, focus_of[id(run)])
                              if run.get("status") == "ok" else ([], ""))
        return cache[id(run)]

    def break_of(run):
        if id(run) not in breaks:
            breaks[id(run)] = first_break_time(run, out_dir)
        return breaks[id(run)]

    for (case, variant), group in group_runs(summary.get("runs", [])).items():
        if len(group) < 2 or case not in declared:
            continue
        variant_declared = declared[case].variant(variant)
        if variant_declared is None or variant_declared.focus is None:
            continue
        for run in group:
            focus_of[id(run)] = variant_declared.focus
        names: list[tuple[str, str]] = []   # (name, kind) in first-seen order
        for run in group:
            for s in series_of(run)[0]:
                if (s.name, s.kind) not in names:
                    names.append((s.name, s.kind))
        if not names:
            continue
        why_not = variant_declared.focus.not_comparable
        for run_a in group:
            for run_b in group:
                if run_a["engine"] == run_b["engine"]:
                    continue
                for name, kind in names:
                    if why_not and run_a.get("status") == run_b.get("status") == "ok":
                        rows.append(check_row(
                            case=case, variant=variant, engine=run_a["engine"], observable=name,
                            reference_kind=f"{ENGINE_PREFIX}{run_b['engine']}",
                            tolerance=_tolerance(kind, tolerances), tolerance_kind="rel",
                            verdict="not-comparable", reason=why_not))
                        continue
                    rows.append(_curve_row(case, variant, run_a, run_b, name, kind,
                                           series_of, tolerances,
                                           min(break_of(run_a), break_of(run_b))))
    return rows


def _curve_row(case, variant, run_a, run_b, name, kind, series_of, tolerances,
               t_break=math.inf):
    """One curve row. Curves are compared only before ``t_break``, the first bond break in
    either run: after it the fragments' motion follows each engine's own break criterion."""
    a_name, b_name = run_a["engine"], run_b["engine"]
    base = dict(case=case, variant=variant, engine=a_name, observable=name,
                reference_kind=f"{ENGINE_PREFIX}{b_name}", tolerance=_tolerance(kind, tolerances),
                tolerance_kind="rel")
    for run, role in ((run_a, ""), (run_b, "reference engine ")):
        status = run.get("status")
        if status != "ok":
            why = f"{role}{run['engine']} run {status}" + (
                f": {run['reason']}" if run.get("reason") else "")
            if role:
                verdict = "not-comparable"
            elif status == "unsupported":
                verdict = "unsupported"
            else:
                verdict = ("not-comparable" if status == "unstable" and
                           run.get("status_expected") else "error")
            return check_row(**base, verdict=verdict, reason=why)
    series_a, why_a = series_of(run_a)
    series_b, why_b = series_of(run_b)
    sa = next((s for s in series_a if s.name == name), None)
    sb = next((s for s in series_b if s.name == name), None)
    if sa is None or sb is None:
        why = why_a or why_b or (f"{a_name if sa is None else b_name} has no {name} "
                                 f"(a different sphere or geometry)")
        return check_row(**base, verdict="not-comparable", reason=why)
    ka, kb = sa.t < t_break, sb.t < t_break
    err = None
    if ka.sum() >= 2 and kb.sum() >= 2:
        err = curve_error(sa.t[ka], sa.y[ka], sb.t[kb], sb.y[kb])
    if err is None:
        return check_row(**base, verdict="not-comparable",
                         reason=f"time ranges of {a_name} and {b_name} do not overlap"
                         + (f" before the first bond break at t = {t_break:.6g} s"
                            if math.isfinite(t_break) else ""))
    span = (f"over t = {err.t0:.6g}..{err.t1:.6g} s ({err.n_points} points"
            + (f", up to the first bond break at t = {t_break:.6g} s"
               if math.isfinite(t_break) else "")
            + f"); max-norm error {_pct(err.max_norm)}, L2 error {_pct(err.l2_norm)}")
    tol = base["tolerance"]
    if err.l2_norm is None:
        ok = err.max_abs_diff == 0.0
        reason = f"reference curve is identically 0; max|a-b| = {err.max_abs_diff:.3g} {span}"
    else:
        ok = err.l2_norm < tol
        reason = (f"{a_name} vs {b_name} {span}" if ok else
                  f"{a_name} vs {b_name}: ||a-b||/||b|| = {err.l2_norm:.3%} >= tolerance "
                  f"{tol:.3%} {span}")
    return check_row(**base, value=err.max_abs_a, reference=err.max_abs_b,
                     abs_error=err.max_abs_diff, rel_error=err.l2_norm,
                     verdict="pass" if ok else "fail", reason=reason)


def _pct(x: float | None) -> str:
    return "undefined" if x is None else f"{x:.3%}"
