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
from PIL import Image

from own_solver.loads import piecewise_linear

from .curves import Geometry, focus_geometry, overlap_series
from .declarations import (
    Curve,
    FigureDeclaration,
    FigureScore,
    Focus,
    SweepDeclaration,
    VariantDeclaration,
)
from .published import figure_engines, score_rows

_CYCLE = ("tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")
#: How declared curves are drawn, by their style (comparisons.declarations.STYLES).
CURVE_STYLE = {"theory": {"color": "tab:red", "lw": 2.2, "alpha": 0.45},
               "identity": {"color": "grey", "lw": 1.0},
               "alternative": {"color": "tab:purple", "lw": 1.0, "ls": "--"},
               "published": {"color": "tab:red", "lw": 1.4, "ls": "--", "marker": "x",
                             "ms": 6}}
THEORY_STYLE = CURVE_STYLE["theory"]
#: Display units of the figures' axes: SI value × factor.
MICRO, MILLI = 1e6, 1e3
#: Resolution and palette of the embedded PNGs: a 6 × 3.6 in figure is 480 px wide, the width
#: the page shows it at, and 64 colours keep anti-aliased lines smooth (the default suite's page
#: stays under 2 MB).
DPI, PNG_COLOURS = 80, 64
#: Colours of a shaded picture (the 3D scenes' spheres) in its palette PNG: 128 looks the same as
#: 256 at the page's size and saves 37 KB over the default suite's seven scenes (it had come
#: within 3 KB of the 2 MB page once all four engines ran periodic_compression).
SHADED_COLOURS = 128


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


def engine_styles(summary: Mapping[str, Any]) -> dict[str, tuple[str, str]]:
    """engine -> (colour, line style), as each adapter declares it (summary ``engines``)."""
    return {e["name"]: (e["style"]["color"], e["style"]["linestyle"])
            for e in summary.get("engines") or () if e.get("style")}


def style(engine: str, index: int = 0,
          styles: Mapping[str, tuple[str, str]] | None = None) -> dict[str, Any]:
    color, ls = (styles or {}).get(engine, (_CYCLE[index % len(_CYCLE)], "-"))
    return {"color": color, "ls": ls, "lw": 1.4, "label": engine}


def draw_curves(ax, curves: Sequence[Curve], x_scale: float = 1.0, y_scale: float = 1.0
                ) -> list[str]:
    """Draw declared curves; returns their captions."""
    captions = []
    for c in curves:
        ax.plot(np.asarray(c.x) * x_scale, np.asarray(c.y) * y_scale, label=c.label,
                **CURVE_STYLE.get(c.style, THEORY_STYLE))
        if c.caption:
            captions.append(c.caption)
    return captions


def optimise_png(png: bytes, colours: int = PNG_COLOURS) -> bytes:
    """``png`` as a palette PNG of at most ``colours`` colours (median cut, no dithering, so
    flat areas stay flat): a line plot needs few colours, and the page embeds every figure."""
    with Image.open(io.BytesIO(png)) as im:
        palette = im.convert("RGB").quantize(colors=colours, method=Image.Quantize.MEDIANCUT,
                                             dither=Image.Dither.NONE)
    buf = io.BytesIO()
    palette.save(buf, format="PNG", optimize=True)
    return buf.getvalue() if buf.tell() < len(png) else png


def png_uri(png: bytes, colours: int = PNG_COLOURS) -> str:
    """A ``data:`` URI of a PNG, optimised (:func:`optimise_png`)."""
    return "data:image/png;base64," + base64.b64encode(optimise_png(png, colours)).decode(
        "ascii")


def optimise_uri(uri: str, colours: int = SHADED_COLOURS) -> str:
    """A PNG ``data:`` URI made by someone else (the 3D scenes), optimised likewise; a shaded
    rendering keeps more colours. Any other URI is returned as it is."""
    head, _, data = uri.partition(",")
    if head != "data:image/png;base64":
        return uri
    return png_uri(base64.b64decode(data), colours)


def to_uri(fig: MplFigure, dpi: int = DPI) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    return png_uri(buf.getvalue())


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


def _contact(er: EngineRun, focus: Focus) -> Contact | None:
    if er.particles is None or er.scenario is None:
        return None
    geom = focus_geometry(er.scenario, focus)
    if geom is None:
        return None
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


def variant_figures(key: str, runs: Sequence[EngineRun], declared: VariantDeclaration | None,
                    styles: Mapping[str, tuple[str, str]] | None = None) -> list[Figure]:
    """Force–overlap, force–time, velocity–time, load–deflection and energy of one variant:
    the engines' curves of the declared focus under the declared theory curves."""
    figs: list[Figure] = []
    curves: dict[str, list[Curve]] = {}
    for c in declared.curves if declared else ():
        curves.setdefault(c.figure, []).append(c)
    focus = declared.focus if declared else None
    contacts = [(er, _contact(er, focus)) for er in runs] if focus is not None else []
    contacts = [(er, c) for er, c in contacts if c is not None]
    if contacts:
        geom = contacts[0][1].geom
        window = next((w for _, c in contacts if (w := _first_contact_window(c))), None)
        if any(c.delta is not None and np.any(c.delta > 0) for _, c in contacts):
            fig, ax = new_figure()
            for i, (er, c) in enumerate(contacts):
                if c.delta is None:
                    continue
                sel = _in_window(c.t, window) & (c.delta > 0)
                ax.plot(c.delta[sel] * MICRO, c.fn[sel], **style(er.engine, i, styles))
            captions = draw_curves(ax, curves.get("force-overlap", ()), MICRO)
            ax.set(xlabel="overlap δ [µm]", ylabel="normal force [N]", title="force–overlap")
            ax.legend(fontsize=8)
            figs.append(Figure(f"{key}-force-overlap", "Force–overlap",
                               f"First contact of sphere {geom.sphere['id']}"
                               + "".join(f"; {c}" for c in captions) + ".", to_uri(fig)))
        for kind, ylabel in (("force", "normal force [N]"), ("velocity", "velocity [m/s]")):
            fig, ax = new_figure()
            for i, (er, c) in enumerate(contacts):
                sel = _in_window(c.t, window)
                y = c.fn if kind == "force" else c.v
                ax.plot(c.t[sel] * MILLI, y[sel], **style(er.engine, i, styles))
            caption = (f"Sphere {geom.sphere['id']}, along "
                       f"{_dir_text(geom.force_dir if kind == 'force' else geom.velocity_dir)}"
                       + (", first contact" if window else ", whole run"))
            for text in draw_curves(ax, curves.get(f"{kind}-time", ()), MILLI):
                caption += f"; {text}"
            ax.set(xlabel="time [ms]", ylabel=ylabel, title=f"{kind}–time")
            ax.legend(fontsize=8)
            figs.append(Figure(f"{key}-{kind}-time", f"{kind.capitalize()}–time", caption,
                               to_uri(fig)))
    ld = _load_deflection(key, runs, curves.get("load-deflection", ()), styles)
    if ld:
        figs.append(ld)
    en = _energy(key, runs, styles)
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
    """The applied force at the sample times (own_solver.loads.piecewise_linear)."""
    times, forces = tuple(load["times_s"]), tuple(load["forces_N"])
    return np.array([piecewise_linear(times, forces, len(times), float(x)) for x in t])


def _load_deflection(key: str, runs: Sequence[EngineRun], curves: Sequence[Curve],
                     styles: Mapping[str, tuple[str, str]] | None) -> Figure | None:
    fig, ax = new_figure()
    drawn = False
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
        ax.plot(defl[:end] * MILLI, p[:end], **style(er.engine, i, styles))
        drawn = True
    if not drawn:
        return None
    caption = "Applied tip force against tip displacement along the load, up to the first break."
    for text in draw_curves(ax, curves, MILLI):
        caption += f" {text[0].upper()}{text[1:]}."
    ax.set(xlabel="tip displacement [mm]", ylabel="applied force [N]", title="load–deflection")
    ax.legend(fontsize=8)
    return Figure(f"{key}-load-deflection", "Load–deflection", caption, to_uri(fig))


ENERGY_TERMS = ("kinetic_J", "rotational_J", "potential_J", "elastic_J", "dissipated_J")


def _energy(key: str, runs: Sequence[EngineRun],
            styles: Mapping[str, tuple[str, str]] | None = None) -> Figure | None:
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
        st = style(er.engine, i, styles)
        ax.plot(e["t_s"] * MILLI, total, **st)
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
def _num(v: Any) -> float | None:
    if isinstance(v, bool):
        return None
    try:
        x = float(v)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def paper_figure(case: str, declared: FigureDeclaration,
                 styles: Mapping[str, tuple[str, str]] | None = None) -> Figure | None:
    """A figure in a paper's axes (:class:`~comparisons.declarations.FigureDeclaration`):
    every engine's points over the published curves."""
    engines = figure_engines(declared)
    if not engines:
        return None
    fig, ax = new_figure()
    for i, eng in enumerate(engines):
        pts = sorted((x, y) for x, e, y in declared.points
                     if e == eng and y is not None and math.isfinite(x))
        if pts:
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", ms=4,
                    **style(eng, i, styles))
    caption = declared.title
    for text in draw_curves(ax, declared.curves):
        caption += f"; {text}"
    if declared.caption:
        caption += f". {declared.caption}"
    for score in declared.scores:
        caption += f". {score_text(case, declared, score)}"
    ax.set(xlabel=declared.x_label, ylabel=declared.y_label, title=f"{case}: {declared.title}")
    ax.legend(fontsize=8)
    return Figure(declared.key, declared.title, caption, to_uri(fig))


def score_text(case: str, declared: FigureDeclaration, score: FigureScore) -> str:
    """One sentence of a paper figure's caption: the curve a part of it is scored against
    and each engine's normalised L1 error and verdict (the rows comparisons.published gives the
    summary)."""
    kind = ", informative" if score.informative else ""
    rows = score_rows(case, declared, score)
    results = ", ".join(
        f"{r['engine']} " + (f"{100.0 * r['rel_error']:.2g} %" if r["rel_error"] is not None
                             else "—") + f" ({r['verdict']})" for r in rows)
    return (f"Scored against {score.label} (normalised L1 error, tolerance "
            f"{100.0 * score.tolerance:g} %{kind}): {results}")


def sweep_figure(key: str, case: str, param: str, observable: str,
                 points: Sequence[tuple[Any, str, float | None]],
                 theory: Sequence[tuple[Any, float | None]],
                 declared: SweepDeclaration | None,
                 styles: Mapping[str, tuple[str, str]] | None = None,
                 fixed_text: str = "") -> Figure:
    """One observable across a sweep (:func:`sweep_plot`) as a report figure."""
    fig, title, caption = sweep_plot(case, param, observable, points, theory, declared, styles,
                                     fixed_text)
    return Figure(key, title, caption, to_uri(fig))


def sweep_plot(case: str, param: str, observable: str,
               points: Sequence[tuple[Any, str, float | None]],
               theory: Sequence[tuple[Any, float | None]],
               declared: SweepDeclaration | None,
               styles: Mapping[str, tuple[str, str]] | None = None,
               fixed_text: str = "") -> tuple[MplFigure, str, str]:
    """One observable across a sweep, drawn: (figure, title, caption). ``points`` = (param
    value, engine, observable value), ``theory`` = (param value, reference) from the theory
    checks, ``declared`` the case's axis labels and curves across the sweep, ``fixed_text`` the
    fixed parameters that tell this sweep from the others of the same parameter (in the title).

    A numeric sweep of three or more values is drawn as lines over the declared curves; a
    categorical one (strings, booleans) or one of two values has no "between", so each value
    is a slot with the engines' points side by side and the theory as a bar across it."""
    xs = [_num(x) for x, _, _ in points]
    numeric = all(x is not None for x in xs)
    if numeric and len(set(xs)) > 2:
        return _sweep_lines(case, param, observable, points, theory, declared, styles,
                            fixed_text)
    return _sweep_slots(case, param, observable, points, theory, declared, styles, fixed_text,
                        numeric)


def _sweep_titles(case: str, param: str, observable: str, fixed_text: str) -> tuple[str, str]:
    """(the figure's own title, the report's title of it)."""
    name = f"{observable} vs {param}"
    return (f"{case}: {name}" + (f"\n{fixed_text}" if fixed_text else ""),
            name + (f" — {fixed_text}" if fixed_text else ""))


def _sweep_lines(case, param, observable, points, theory, declared, styles, fixed_text
                 ) -> tuple[MplFigure, str, str]:
    fig, ax = new_figure()
    engines = list(dict.fromkeys(e for _, e, _ in points))
    for i, eng in enumerate(engines):
        pts = sorted((_num(x), y) for x, e, y in points if e == eng and y is not None)
        if pts:
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", ms=4,
                    **style(eng, i, styles))
    tpts = sorted((_num(x), y) for x, y in theory if y is not None)
    caption = f"{observable} against {param}"
    if tpts:
        ax.plot([p[0] for p in tpts], [p[1] for p in tpts], marker="s", ms=7, ls="none",
                mfc="none", color="tab:red", label="theory (per variant)")
    if declared is not None:
        for text in draw_curves(ax, declared.curves):
            caption += f"; {text}"
    xl, yl = (declared.x_label, declared.y_label) if declared else (param, observable)
    inner, title = _sweep_titles(case, param, observable, fixed_text)
    ax.set(xlabel=xl, ylabel=yl, title=inner)
    ax.legend(fontsize=8)
    return fig, title, caption


def _category(x: Any) -> str:
    """A categorical parameter value as the variant names write it (booleans true/false)."""
    return ("true" if x else "false") if isinstance(x, bool) else str(x)


#: Half the width of a value's slot that the engines' points spread over, and of its theory bar.
SLOT_SPREAD, SLOT_BAR = 0.22, 0.34


def _sweep_slots(case, param, observable, points, theory, declared, styles, fixed_text,
                 numeric: bool) -> tuple[MplFigure, str, str]:
    values = sorted({_num(x) for x, _, _ in points}) if numeric else \
        sorted({_category(x) for x, _, _ in points})
    labels = [f"{v:g}" for v in values] if numeric else values

    def slot(x: Any) -> int:
        return values.index(_num(x) if numeric else _category(x))

    fig, ax = new_figure()
    engines = list(dict.fromkeys(e for _, e, _ in points))
    n = len(engines)
    for i, eng in enumerate(engines):
        offset = 0.0 if n == 1 else SLOT_SPREAD * (2 * i / (n - 1) - 1)
        pts = sorted((slot(x) + offset, y) for x, e, y in points if e == eng and y is not None)
        if pts:
            st = {**style(eng, i, styles), "ls": "none"}
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", ms=6, **st)
    drawn = False
    for x, y in theory:
        if y is not None:
            ax.hlines(y, slot(x) - SLOT_BAR, slot(x) + SLOT_BAR, color="tab:red", lw=2.2,
                      alpha=0.6, label=None if drawn else "theory (per variant)")
            drawn = True
    ax.set_xticks(range(len(values)), labels, fontsize=8)
    ax.set_xlim(-0.6, len(values) - 0.4)
    xl = param if declared is None else declared.x_label
    yl = observable if declared is None else declared.y_label
    inner, title = _sweep_titles(case, param, observable, fixed_text)
    ax.set(xlabel=xl, ylabel=yl, title=inner)
    ax.legend(fontsize=8)
    what = "two values" if numeric else "categories"
    return fig, title, (f"{observable} at each value of {param} ({what}: the engines side by "
                        f"side at each value, the red bar is the theory)")
