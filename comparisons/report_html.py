"""``report.html``: one self-contained page (inline CSS, images as base64 PNG, no scripts, no
network), readable straight from disk.

Order: the summary matrix (case × engine, coloured by the worst verdict, counts per verdict),
failures first; then per case: the physics in a few lines with the formula, the parameters, the
native-parameter translation per engine, a 3D picture of the scenario at t = 0, the plots
(every engine overlaid on theory; sweeps grouped into one plot per observable), the checks,
and relative links to every run directory.
"""

from __future__ import annotations

import importlib.resources
import re
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import jinja2

from . import plots
from .curves import read_scenario, read_table, resolve_run_dir
from .declarations import CaseDeclaration, Notes, declarations_of, find_sweeps
from .pairwise import finite_number
from .scene3d import render_scenes
from .summary_view import (
    SEVERITY,
    VERDICTS,
    cases_of,
    check_family,
    check_message,
    counts_text,
    engines_of,
    fmt_num,
    fmt_rel,
    fmt_tol,
    matrix,
    ordered,
    run_link,
    verdict_counts,
    worst,
)

#: Per-variant plots are drawn for at most this many variants of a case (sweeps are grouped).
MAX_VARIANT_PLOTS = 3

TEMPLATES = ("report.html.j2", "check_table.j2", "report.css")


def _template_text(name: str) -> str:
    """A file of the report's templates (package data ``comparisons/templates``)."""
    return (importlib.resources.files("comparisons.templates") / name).read_text(
        encoding="utf-8")


def _status_class(status: str) -> str:
    """CSS verdict class of a run status."""
    return {"ok": "pass", "unsupported": "unsupported"}.get(status, "error")


def slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_-]+", "-", text).strip("-") or "x"


def _check_view(c: Mapping[str, Any]) -> dict[str, Any]:
    return {"case": c["case"], "variant": c["variant"], "engine": c["engine"],
            "observable": c["observable"], "reference_kind": c["reference_kind"],
            "value": fmt_num(c.get("value")), "reference": fmt_num(c.get("reference")),
            "abs_error": fmt_num(c.get("abs_error"), 4), "rel_error": fmt_rel(c.get("rel_error")),
            "tolerance": fmt_tol(c), "verdict": c["verdict"], "reason": c.get("reason") or "",
            "message": check_message(c)}


def _sorted_checks(checks: Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    return sorted(checks, key=lambda c: -SEVERITY.get(c["verdict"], 5))


# --- sweeps ---------------------------------------------------------------------------------
def _sweep_figures(case: str, runs: Sequence[Mapping[str, Any]],
                   checks: Sequence[Mapping[str, Any]], declared: CaseDeclaration | None,
                   styles: Mapping[str, tuple[str, str]]) -> list[plots.Figure]:
    """One figure per (sweep, observable): the engines' values, the per-variant references of
    the theory checks, and the curves the case declares across the sweep."""
    figs = []
    theory = {(c["variant"], c["observable"]): c.get("reference") for c in checks
              if c.get("reference_kind") == "theory"}
    for k, sw in enumerate(find_sweeps(runs)):
        p = sw["param"]
        members = [r for r in runs if r["variant"] in sw["variants"]]
        observables = ordered(o for r in members for o, v in (r.get("observables") or {}).items()
                              if v is None or finite_number(v) is not None)
        for obs in observables:
            points = [(r["params"].get(p), r["engine"],
                       finite_number((r.get("observables") or {}).get(obs))) for r in members]
            if not any(y is not None for _, _, y in points):
                continue
            theo = [(next(r["params"].get(p) for r in members if r["variant"] == v),
                     finite_number(theory.get((v, obs)))) for v in sw["variants"]]
            sweep = declared.sweep(p, obs, sw["fixed"]) if declared else None
            fig = plots.sweep_figure(f"{slug(case)}-sweep{k}-{slug(obs)}", case, p, obs, points,
                                     theo, sweep, styles)
            if fig is not None:
                figs.append(fig)
    return figs


# --- loading a variant's runs ---------------------------------------------------------------
def _load_runs(runs: Sequence[Mapping[str, Any]], out_dir: Path) -> list[plots.EngineRun]:
    out = []
    for r in runs:
        if r.get("status") != "ok":
            continue
        d = resolve_run_dir(r, out_dir)
        if d is None:
            continue
        out.append(plots.EngineRun(r["engine"], r, d, read_scenario(d),
                                   read_table(d, "particles"), read_table(d, "energy"),
                                   read_table(d, "bonds")))
    return out


def _scenario_for(runs: Sequence[Mapping[str, Any]], out_dir: Path) -> dict[str, Any] | None:
    for r in runs:
        s = read_scenario(resolve_run_dir(r, out_dir))
        if s is not None:
            return s
    return None


# --- the page -------------------------------------------------------------------------------
def html_report(summary: Mapping[str, Any], out_dir: Path, *, use_pyvista: bool = True) -> str:
    out_dir = Path(out_dir)
    engines = engines_of(summary)
    declarations = declarations_of(summary)
    styles = plots.engine_styles(summary)
    cells = matrix(summary)
    case_names = cases_of(summary)
    matrix_rows = []
    for case in case_names:
        row = {"case": case, "id": slug(case), "cells": []}
        for e in engines:
            cnt = cells.get((case, e))
            row["cells"].append({"worst": worst(cnt) if cnt else None,
                                 "counts": [(v, n) for v, n in (cnt or {}).items() if n]})
        matrix_rows.append(row)
    total = verdict_counts(summary["checks"])

    scenes_in: dict[str, dict[str, Any]] = {}
    cases = []
    for case in case_names:
        runs = [r for r in summary["runs"] if r["case"] == case]
        checks = [c for c in summary["checks"] if c["case"] == case]
        variants = ordered([r["variant"] for r in runs] + [c["variant"] for c in checks])
        rep = "default" if "default" in variants else (variants[0] if variants else "—")
        rep_run = next((r for r in runs if r["variant"] == rep), runs[0] if runs else None)
        declared = declarations.get(case)
        notes = declared.notes if declared else Notes("The results carry no declaration of "
                                                      "this case (written by an older version).")
        scenario = _scenario_for([r for r in runs if r["variant"] == rep] + runs, out_dir)
        if scenario is not None:
            scenes_in[slug(case)] = scenario

        native = []
        for v in variants:
            vr = [r for r in runs if r["variant"] == v]
            if not vr:
                continue
            native.append({"variant": v, "engines": [
                {"engine": r["engine"], "version": r.get("engine_version") or "",
                 "status": r["status"],
                 "rows": [(k, fmt_num(x, 10)) for k, x in
                           (r.get("native_parameters") or {}).items()]} for r in vr]})

        figure_groups = []
        paper = [f for f in (plots.paper_figure(case, d, styles)
                             for d in (declared.figures if declared else ())) if f is not None]
        if paper:
            figure_groups.append({"title": "as the paper draws it: every engine over the "
                                           "published curve", "figures": paper})
        plot_variants = [v for v in [rep] + [v for v in variants if v != rep]][:MAX_VARIANT_PLOTS]
        for v in plot_variants:
            loaded = _load_runs([r for r in runs if r["variant"] == v], out_dir)
            figs = plots.variant_figures(f"{slug(case)}-{slug(v)}", loaded,
                                         declared.variant(v) if declared else None, styles)
            if figs:
                figure_groups.append({"title": f"variant {v}", "figures": figs})
        sweep_figs = _sweep_figures(case, runs, checks, declared, styles)
        if sweep_figs:
            figure_groups.append({"title": "sweeps (variants differing in one parameter)",
                                  "figures": sweep_figs})
        skipped = len(variants) - len(plot_variants)
        families = []
        for key, title in (("theory", "Against theory"), ("engine", "Between engines"),
                           ("curve", "Curve agreement between engines")):
            fam = _sorted_checks([c for c in checks if check_family(c) == key])
            if fam:
                cnt = verdict_counts(fam)
                families.append({"key": key, "title": title, "counts_text": counts_text(cnt),
                                 "open": key == "theory" or bool(cnt["fail"] or cnt["error"]),
                                 "checks": [_check_view(c) for c in fam]})
        cases.append({
            "name": case, "id": slug(case), "physics": notes.physics,
            "formula": notes.formula, "rep_variant": rep, "variants": variants,
            "params": [(k, fmt_num(x, 10)) for k, x in ((rep_run or {}).get("params") or {}
                                                       ).items()],
            "native": native, "figure_groups": figure_groups,
            "plot_note": (f"Per-variant plots are shown for {len(plot_variants)} of "
                          f"{len(variants)} variants; the sweep plots cover the rest."
                          if skipped > 0 else ""),
            "families": families, "counts_text": counts_text(verdict_counts(checks)),
            "runs": [{"variant": r["variant"], "engine": r["engine"],
                      "version": r.get("engine_version") or "—", "status": r["status"],
                      "wall": fmt_num(r.get("wall_s"), 3), "reason": r.get("reason") or "",
                      "link": run_link(r, out_dir), "run_dir": r.get("run_dir") or "—"}
                     for r in runs],
            "scene_uri": "", "scene_note": "no scenario.json found in the run directories",
        })

    scenes = render_scenes(scenes_in, use_pyvista=use_pyvista)
    for c in cases:
        if c["id"] in scenes:
            uri, how = scenes[c["id"]]
            c["scene_uri"] = uri
            c["scene_note"] = (f"Spheres (grey: fixed, orange: loaded), walls, bonds and initial "
                               f"velocities (blue), gravity (black) of variant {c['rep_variant']};"
                               f" drawn with {how}.")

    env = jinja2.Environment(autoescape=True, undefined=jinja2.StrictUndefined)
    env.filters["status_class"] = _status_class
    macro = env.from_string(_template_text("check_table.j2")).module.check_table
    problems = [_check_view(c) for c in _sorted_checks(
        [c for c in summary["checks"] if c["verdict"] in ("fail", "error")])]
    return env.from_string(_template_text("report.html.j2")).render(
        css=_template_text("report.css"), engines=engines, n_runs=len(summary["runs"]),
        n_checks=len(summary["checks"]),
        total_text=counts_text(total), total_counts=[(v, n) for v, n in total.items() if n],
        written=time.strftime("%Y-%m-%d %H:%M:%S"), matrix_rows=matrix_rows, cases=cases,
        problems=problems, check_table=macro, verdicts=VERDICTS)
