"""Report figures (matplotlib Agg, no pyplot state): every engine overlaid on theory.

Each function takes the loaded runs of one (case, variant) or of one sweep and returns a
:class:`Figure` (title, caption, PNG as a ``data:`` URI) or None when the data do not allow it.
"""

from __future__ import annotations

import base64
import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure as MplFigure

from . import theory_curves as th
from .curves import Geometry, overlap_series, scenario_geometry

ENGINE_STYLE = {"own": ("black", "-"), "liggghts": ("tab:blue", "--"),
                "yade": ("tab:orange", "-."), "lammps": ("tab:green", ":")}
_CYCLE = ("tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")
THEORY_STYLE = {"color": "tab:red", "lw": 2.2, "alpha": 0.45}


@dataclass
class EngineRun:
    """One run of a (case, variant) with its tables loaded (None where missing)."""

    engine: str
    run: Mapping[str, Any]
    run_dir: Path | None
    scenario: dict[str, Any] | None
    particles: pd.DataFrame | None = None
    energy: pd.DataFrame | None = None
    bonds: pd.DataFrame | None = None


@dataclass
class Figure:
    key: str
    title: str
    caption: str
    uri: str
    extra: dict[str, Any] = field(default_factory=dict)


def style(engine: str, index: int = 0) -> dict[str, Any]:
    color, ls = ENGINE_STYLE.get(engine, (_CYCLE[index % len(_CYCLE)], "-"))
    return {"color": color, "ls": ls, "lw": 1.4, "label": engine}


def to_uri(fig: MplFigure, dpi: int = 90) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def new_figure(w: float = 6.0, h: float = 3.6):
    fig = MplFigure(figsize=(w, h))
    ax = fig.add_subplot(1, 1, 1)
    ax.grid(True, alpha=0.3)
    return fig, ax


# --- per-variant series --------------------------------------------------------------------
@dataclass
class Contact:
    t: np.ndarray
    delta: np.ndarray | None
    fn: np.ndarray
    v: np.ndarray
    geom: Geometry


def _contact(er: EngineRun) -> Contact | None:
    if er.particles is None or er.scenario is None:
        return None
    geom = scenario_geometry(er.scenario)
    s = er.particles[er.particles["id"] == geom.sphere["id"]].sort_values("t_s")
    if len(s) == 0:
        return None
    f = s[["fx_N", "fy_N", "fz_N"]].to_numpy(float) @ geom.force_dir
    v = s[["vx_m_s", "vy_m_s", "vz_m_s"]].to_numpy(float) @ geom.velocity_dir
    return Contact(s["t_s"].to_numpy(float), overlap_series(er.particles, geom), f, v, geom)


def _first_contact_window(c: Contact) -> tuple[float, float] | None:
    """[start, end] of the first contact (overlap > 0), widened by 15 % on each side."""
    if c.delta is None:
        return None
    on = np.flatnonzero(c.delta > 0)
    if len(on) == 0:
        return None
    i0 = on[0]
    gaps = np.flatnonzero(np.diff(on) > 1)
    i1 = on[gaps[0]] if len(gaps) else on[-1]
    t0, t1 = c.t[max(i0 - 1, 0)], c.t[min(i1 + 1, len(c.t) - 1)]
    pad = 0.15 * (t1 - t0) if t1 > t0 else 0.0
    if i0 == 0 and i1 == len(c.t) - 1:  # in contact the whole run (slope, resting)
        return None
    return t0 - pad, t1 + pad


def _v_impact(scenario: Mapping[str, Any], geom: Geometry) -> tuple[float, float] | None:
    """(time of first touch, normal approach speed then) from the initial state, or None."""
    s = geom.sphere
    x0, v0 = np.asarray(s["position_m"], float), np.asarray(s["velocity_m_s"], float)
    r = float(s["radius_m"])
    g = np.asarray(scenario.get("gravity_m_s2") or (0, 0, 0), float)
    n = geom.force_dir
    if geom.wall is not None:
        gap = float((x0 - np.asarray(geom.wall["point_m"], float)) @ n) - r
        vn, gn = float(v0 @ n), float(g @ n)
    elif geom.partner is not None:
        p = geom.partner
        gap = float(np.linalg.norm(x0 - np.asarray(p["position_m"], float))) - r - float(
            p["radius_m"])
        vn = float((v0 - np.asarray(p["velocity_m_s"], float)) @ n)
        gn = 0.0 if not p.get("fixed") else float(g @ n)
    else:
        return None
    if gap < 0:
        return None
    if gn == 0.0:
        if vn >= 0:
            return None
        t = gap / -vn
    else:  # gap + vn t + gn t^2 / 2 = 0, first positive root
        disc = vn * vn - 2.0 * gn * gap
        if disc < 0:
            return None
        roots = [(-vn - math.sqrt(disc)) / gn, (-vn + math.sqrt(disc)) / gn]
        pos = [t for t in roots if t >= 0]
        if not pos:
            return None
        t = min(pos)
    v_imp = -(vn + gn * t)
    return (t, v_imp) if v_imp > 0 else None


def variant_figures(key: str, runs: Sequence[EngineRun], theory_refs: Mapping[str, float],
                    params: Mapping[str, Any] | None = None) -> list[Figure]:
    """Force–overlap, force–time, velocity–time, load–deflection and energy of one variant."""
    figs: list[Figure] = []
    contacts = [(er, _contact(er)) for er in runs]
    contacts = [(er, c) for er, c in contacts if c is not None]
    if not contacts:
        return figs
    scenario = contacts[0][0].scenario
    geom = contacts[0][1].geom
    consts = th.contact_constants(scenario, geom.sphere, geom.wall, geom.partner)
    window = next((w for _, c in contacts if (w := _first_contact_window(c))), None)
    elastic = (scenario["contact"].get("normal_model") == "hertz"
               and float(scenario["contact"].get("restitution", 1.0)) == 1.0)
    impact = _v_impact(scenario, geom) if window else None
    hertz_t = None
    if elastic and impact and consts:
        hertz_t = th.hertz_impact_curve(consts, impact[1])

    # force–overlap
    if consts and any(c.delta is not None and np.any(c.delta > 0) for _, c in contacts):
        fig, ax = new_figure()
        dmax = 0.0
        for i, (er, c) in enumerate(contacts):
            if c.delta is None:
                continue
            sel = _in_window(c.t, window) & (c.delta > 0)
            ax.plot(c.delta[sel] * 1e6, c.fn[sel], **style(er.engine, i))
            dmax = max(dmax, float(np.max(c.delta[sel], initial=0.0)))
        d = np.linspace(0.0, dmax * 1.05, 200)
        f, formula = th.normal_force(scenario, consts, d)
        ax.plot(d * 1e6, f, label="theory (elastic)", **THEORY_STYLE)
        ax.set(xlabel="overlap δ [µm]", ylabel="normal force [N]", title="force–overlap")
        ax.legend(fontsize=8)
        figs.append(Figure(f"{key}-force-overlap", "Force–overlap",
                           f"First contact of sphere {geom.sphere['id']}; theory: {formula}.",
                           to_uri(fig)))

    for kind, ylabel in (("force", "normal force [N]"), ("velocity", "velocity [m/s]")):
        fig, ax = new_figure()
        for i, (er, c) in enumerate(contacts):
            sel = _in_window(c.t, window)
            y = c.fn if kind == "force" else c.v
            ax.plot(c.t[sel] * 1e3, y[sel], **style(er.engine, i))
        caption = (f"Sphere {geom.sphere['id']}, along "
                   f"{_dir_text(geom.force_dir if kind == 'force' else geom.velocity_dir)}"
                   + (", first contact" if window else ", whole run"))
        if kind == "force" and hertz_t is not None:
            t, _, f = hertz_t
            ax.plot((t + impact[0]) * 1e3, f, label="Hertz (undamped ODE)", **THEORY_STYLE)
            caption += "; theory: undamped Hertz impact from the first touch"
        if kind == "velocity" and "acceleration_m_s2" in theory_refs and not window:
            t_all = contacts[0][1].t
            a = theory_refs["acceleration_m_s2"]
            v0 = float(contacts[0][1].v[0])
            ax.plot(t_all * 1e3, v0 + a * t_all, label=f"theory a = {a:.5g} m/s²",
                    **THEORY_STYLE)
            caption += f"; theory: v = v₀ + a t with a = {a:.6g} m/s²"
        ax.set(xlabel="time [ms]", ylabel=ylabel, title=f"{kind}–time")
        ax.legend(fontsize=8)
        figs.append(Figure(f"{key}-{kind}-time", f"{kind.capitalize()}–time", caption,
                           to_uri(fig)))

    ld = _load_deflection(key, runs, theory_refs, params or {})
    if ld:
        figs.append(ld)
    en = _energy(key, runs)
    if en:
        figs.append(en)
    return figs


def _in_window(t: np.ndarray, window: tuple[float, float] | None) -> np.ndarray:
    if window is None:
        return np.ones_like(t, dtype=bool)
    return (t >= window[0]) & (t <= window[1])


def _dir_text(v: np.ndarray) -> str:
    k = int(np.argmax(np.abs(v)))
    if abs(abs(v[k]) - 1.0) < 1e-12:
        return ("+" if v[k] > 0 else "−") + "xyz"[k]
    return "(" + ", ".join(f"{x:.3g}" for x in v) + ")"


def _load_magnitude(load: Mapping[str, Any], t: np.ndarray) -> np.ndarray:
    """Load.magnitude_N (scenario.py): piecewise linear, last segment extended."""
    times = np.asarray(load["times_s"], float)
    forces = np.asarray(load["forces_N"], float)
    if len(times) == 1:
        return np.full_like(t, forces[0])
    out = np.interp(t, times, forces)
    slope = (forces[-1] - forces[-2]) / (times[-1] - times[-2])
    late = t > times[-1]
    out[late] = forces[-1] + slope * (t[late] - times[-1])
    return out


def _load_deflection(key: str, runs: Sequence[EngineRun], theory_refs: Mapping[str, float],
                     params: Mapping[str, Any]) -> Figure | None:
    fig, ax = new_figure()
    drawn = False
    p_max = 0.0
    for i, er in enumerate(runs):
        if er.particles is None or er.scenario is None or not er.scenario.get("loads"):
            continue
        load = er.scenario["loads"][0]
        d = np.asarray(load["direction"], float)
        s = er.particles[er.particles["id"] == load["sphere_id"]].sort_values("t_s")
        if len(s) < 2:
            continue
        t = s["t_s"].to_numpy(float)
        x = s[["x_m", "y_m", "z_m"]].to_numpy(float)
        defl = (x - x[0]) @ d
        p = _load_magnitude(load, t)
        end = len(t)
        if er.bonds is not None and len(er.bonds):
            broken = er.bonds[~er.bonds["intact"].astype(bool)]
            if len(broken):
                end = int(np.searchsorted(t, float(broken["t_s"].min()), side="right"))
        ax.plot(defl[:end] * 1e3, p[:end], **style(er.engine, i))
        p_max = max(p_max, float(np.max(np.abs(p[:end]), initial=0.0)))
        drawn = True
    if not drawn:
        return None
    caption = "Applied tip force against tip displacement along the load, up to the first break."
    ref = theory_refs.get("tip_deflection_m")
    tip = _num(params.get("tip_load_N"))
    if ref is not None and tip:
        pp = np.linspace(0.0, p_max, 50)
        ax.plot(pp * ref / tip * 1e3, pp, label="theory (static, linear)", **THEORY_STYLE)
        caption += f" Theory: δ = P·{ref / tip:.4g} m/N (exact discrete chain, {ref:.4g} m at " \
                   f"{tip:.4g} N)."
    ax.set(xlabel="tip displacement [mm]", ylabel="applied force [N]", title="load–deflection")
    ax.legend(fontsize=8)
    return Figure(f"{key}-load-deflection", "Load–deflection", caption, to_uri(fig))


ENERGY_TERMS = ("kinetic_J", "rotational_J", "potential_J", "elastic_J", "dissipated_J")


def _energy(key: str, runs: Sequence[EngineRun]) -> Figure | None:
    fig, ax = new_figure()
    drawn = False
    for i, er in enumerate(runs):
        e = er.energy
        if e is None or len(e) == 0:
            continue
        e = e.sort_values("t_s")
        cols = [c for c in ENERGY_TERMS if c in e and np.isfinite(e[c].to_numpy(float)).all()]
        if not cols:
            continue
        total = e[cols].to_numpy(float).sum(axis=1)
        st = style(er.engine, i)
        ax.plot(e["t_s"] * 1e3, total, **st)
        if "kinetic_J" in cols:
            ax.plot(e["t_s"] * 1e3, e["kinetic_J"], color=st["color"], ls=st["ls"], lw=0.8,
                    alpha=0.5, label=f"{er.engine} kinetic")
        drawn = True
    if not drawn:
        return None
    ax.set(xlabel="time [ms]", ylabel="energy [J]", title="energy balance")
    ax.legend(fontsize=7)
    return Figure(f"{key}-energy", "Energy balance",
                  "Sum of the energy terms each engine reports (kinetic + rotational + potential "
                  "+ elastic + dissipated, where present): flat when the books balance; thin "
                  "lines are the kinetic energy.", to_uri(fig))


# --- sweeps --------------------------------------------------------------------------------
SWEEP_LABELS = {("restitution_drop", "restitution", "restitution_measured"):
                ("e_in (requested restitution)", "e_out (measured)")}


def _num(v: Any) -> float | None:
    if isinstance(v, bool):
        return None
    try:
        x = float(v)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def sweep_figure(key: str, case: str, param: str, observable: str,
                 points: Sequence[tuple[Any, str, float | None]],
                 theory: Sequence[tuple[Any, float | None]],
                 fixed: Mapping[str, Any]) -> Figure | None:
    """One observable across a sweep: ``points`` = (param value, engine, observable value),
    ``theory`` = (param value, reference) from the theory checks, ``fixed`` the other params."""
    xs = [_num(x) for x, _, _ in points]
    numeric = all(x is not None for x in xs)
    cats = sorted({str(x) for x, _, _ in points}) if not numeric else []

    def xpos(x):
        return _num(x) if numeric else cats.index(str(x))

    fig, ax = new_figure()
    engines = list(dict.fromkeys(e for _, e, _ in points))
    for i, eng in enumerate(engines):
        pts = sorted((xpos(x), y) for x, e, y in points if e == eng and y is not None)
        if pts:
            st = style(eng, i)
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", ms=4, **st)
    tpts = sorted((xpos(x), y) for x, y in theory if y is not None)
    caption = f"{observable} against {param}"
    if tpts:
        ax.plot([p[0] for p in tpts], [p[1] for p in tpts], marker="s", ms=7, ls="none",
                mfc="none", color="tab:red", label="theory (per variant)")
    if numeric and xs:
        lo, hi = min(xs), max(xs)
        grid = np.linspace(lo, hi, 200)
        if (case == "restitution_drop" and param == "restitution"
                and observable == "restitution_measured"):
            ax.plot(grid, grid, color="grey", lw=1, label="identity e_out = e_in")
            g2 = grid[grid > 0]
            ax.plot(g2, th.clamped_standard_restitution(g2), color="tab:purple", lw=1,
                    ls="--", label="clamped, standard law")
            caption += ("; grey: identity (clamp-corrected or tension allowed), purple: the "
                        "standard ln-e law with the force clamped at zero (0.5 → 0.5503)")
        if case == "friction_slope" and observable == "acceleration_m_s2" and param in (
                "friction", "slope_deg"):
            g = _num(fixed.get("gravity_m_s2")) or 9.81
            theta = _num(fixed.get("slope_deg"))
            mu = _num(fixed.get("friction"))
            if param == "friction" and theta is not None:
                ys = [th.slope_acceleration(g, theta, m) for m in grid]
            elif param == "slope_deg" and mu is not None:
                ys = [th.slope_acceleration(g, t, mu) for t in grid]
            else:
                ys = None
            if ys is not None:
                ax.plot(grid, ys, label="5/7 g sinθ  |  g(sinθ − μ cosθ)", **THEORY_STYLE)
                caption += ("; theory: 5/7 g sin θ while tan θ ≤ 3.5 μ (rolling), "
                            "g(sin θ − μ cos θ) beyond (sliding)")
    if not numeric:
        ax.set_xticks(range(len(cats)), cats, rotation=20, fontsize=8)
    xl, yl = SWEEP_LABELS.get((case, param, observable), (param, observable))
    ax.set(xlabel=xl, ylabel=yl, title=f"{case}: {observable} vs {param}")
    ax.legend(fontsize=8)
    return Figure(key, f"{observable} vs {param}", caption, to_uri(fig))
