"""``report.html``: one self-contained page (inline CSS, images as base64 PNG, no scripts, no
network), readable straight from disk.

Order, so that the first screen answers "who is right, by how much":

1. the accuracy table (``id="accuracy"``, :func:`comparisons.accuracy.accuracy_rows`): per case
   and observable each engine's error against theory — the default variant's and the worst
   over the variants, named — coloured against the tolerance, and the spread between engines;
2. the summary matrices (``id="summary"``): case × engine, only that engine's own checks
   against theory; case × engine pair, the comparisons between two engines, each pair once.
   A cell is coloured by its failures, else its passes; what could not be judged and the
   variants an engine could not run are written beside them. Then the failures and errors;
3. per case: the physics in a few lines with the formula, the parameters, the
   native-parameter translation per engine, a 3D picture of the scenario at t = 0, the plots
   (every engine overlaid on theory; one plot per sweep and observable, its title naming the
   fixed parameters that set it apart), the checks (failures, passes, then — collapsed — what
   was not comparable or unsupported; between engines one row per variant and observable with
   every engine's value and the spread), and relative links to every run directory.

Pitfall demonstrations (``translation`` = ``naive``) count neither in the accuracy table nor in
the matrices; their checks are listed in their case.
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
from .accuracy import Agreement, Error, accuracy_rows, agreement_rows, grade, worse_than_default
from .curves import read_scenario, read_table, resolve_run_dir
from .declarations import CaseDeclaration, Notes, declarations_of, find_sweeps, sweep_labels
from .pairwise import finite_number
from .pitfalls import pitfall_groups, pitfall_rows, pitfalls_lead
from .published import published_table
from .scene3d import render_scenes
from .summary_view import (
    NOT_JUDGED,
    TABLE_ORDER,
    VERDICTS,
    Cell,
    cases_of,
    cell_parts,
    check_family,
    counts_text,
    engines_of,
    fmt_error,
    fmt_num,
    fmt_rel,
    fmt_tol,
    matrix,
    ordered,
    pair_matrix,
    pairs_of,
    run_link,
    table_order,
    verdict_counts,
)

#: Per-variant plots are drawn for at most this many variants of a case (sweeps are grouped).
MAX_VARIANT_PLOTS = 2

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
            "tolerance": fmt_tol(c), "verdict": c["verdict"], "reason": c.get("reason") or ""}


def _split(rows: Sequence[Any], verdict_of) -> dict[str, Any]:
    """Rows in table order, the judged ones (failures, passes) apart from the collapsed rest
    (not comparable, unsupported), with the counts of the rest for its summary line."""
    rest = [r for r in rows if verdict_of(r) in NOT_JUDGED]
    return {"judged": [r for r in rows if verdict_of(r) not in NOT_JUDGED], "rest": rest,
            "rest_text": counts_text(verdict_counts({"verdict": verdict_of(r)} for r in rest))}


def _native_rows(run: Mapping[str, Any], base: Mapping[str, Any] | None) -> dict[str, Any]:
    """A run's native parameters: all of them, or with ``base`` (the same engine's in the
    representative variant) only those that differ — what the variant changed in the
    translation, which a full table per variant buries (and the page would carry hundreds of
    repeated rows). ``note`` when nothing is listed."""
    params = run.get("native_parameters") or {}
    rows = [(k, fmt_num(x, 10)) for k, x in params.items()
            if base is None or k not in base or base[k] != x]
    note = "" if rows else ("none recorded" if not params else "as in that variant")
    return {"rows": rows, "note": note}


# --- the accuracy table and the matrices ----------------------------------------------------
def _error_view(e: Error | None) -> dict[str, Any] | None:
    if e is None:
        return None
    # A zero error is everywhere: no variant is the worst, no pair differs.
    return {"text": fmt_error(e.value, e.tolerance_kind), "grade": e.grade,
            "variant": e.variant if e.value else "",
            "pair": "–".join(e.pair) if e.value else ""}


def _accuracy_view(summary: Mapping[str, Any]) -> list[dict[str, Any]]:
    rows = accuracy_rows(summary)
    out = []
    for k, row in enumerate(rows):
        first = k == 0 or rows[k - 1].case != row.case
        out.append({
            "case": row.case, "id": slug(row.case), "observable": row.observable,
            "first": first, "variants": row.variants,
            "tolerance": "" if row.tolerance is None else fmt_tol(
                {"tolerance": row.tolerance, "tolerance_kind": row.tolerance_kind}),
            "engines": [{**_default_and_worst(a.default, a.worst, a.variants),
                         "coverage": (f"{a.variants} of {row.variants} variants"
                                      if a.worst and a.variants != row.variants else ""),
                         "note": a.note or ("" if a.worst else "—")} for a in row.engines],
            "spread": _default_and_worst(row.spread_default, row.spread,
                                         row.spread_variants)})
    return out


def _published_view(summary: Mapping[str, Any], engines: Sequence[str]
                    ) -> list[dict[str, Any]]:
    """The accuracy section's table of the published-curve scores (comparisons.published):
    per score each engine's normalised L1 error, graded against its tolerance, and verdict."""
    out = []
    for entry in published_table(summary):
        cells = []
        for e in engines:
            c = entry["rows"].get(e)
            error = None if c is None else finite_number(c.get("rel_error"))
            cells.append(None if c is None else {
                "text": "—" if error is None else fmt_rel(error), "grade": grade(c),
                "verdict": c["verdict"], "reason": c.get("reason") or ""})
        out.append({"case": entry["case"], "key": entry["figure"],
                    "observable": entry["observable"], "label": entry["label"],
                    "tolerance": fmt_rel(entry["tolerance"]),
                    "informative": entry["informative"], "cells": cells})
    return out


def _default_and_worst(default: Error | None, worst: Error | None, variants: int
                       ) -> dict[str, Any]:
    """The default variant's error, and the worst where another variant is worse (else
    ``also_worst`` when there are other variants: the default is the worst of them)."""
    further = worse_than_default(default, worst)
    return {"default": _error_view(default), "worst": _error_view(further),
            "also_worst": default is not None and further is None and variants > 1}


def _cell_view(cell: Cell | None) -> dict[str, Any]:
    if cell is None:
        return {"verdict": None, "parts": []}
    return {"verdict": cell.verdict, "parts": cell_parts(cell)}


# --- the checks between engines -------------------------------------------------------------
def _agreement_view(a: Agreement, engines: Sequence[str]) -> dict[str, Any]:
    values = dict(a.values)
    return {"variant": a.variant, "observable": a.observable,
            "values": [fmt_num(values[e]) if e in values else "" for e in engines],
            "spread": _error_view(a.spread), "verdict": a.verdict,
            "pairs": counts_text(a.counts), "reason": a.reason,
            "tolerance": fmt_tol({"tolerance": a.tolerance, "tolerance_kind": a.tolerance_kind})}


# --- sweeps ---------------------------------------------------------------------------------
def _covered_pairs(sweeps: Sequence[Mapping[str, Any]]) -> set[int]:
    """Indices of the sweeps of two variants whose variants all lie on sweeps of three or more
    values: their points are drawn there already (the restitution arms at one e each)."""
    on_long = {v for sw in sweeps if len(sw["variants"]) > 2 for v in sw["variants"]}
    return {k for k, sw in enumerate(sweeps)
            if len(sw["variants"]) <= 2 and set(sw["variants"]) <= on_long}


def _sweep_figures(case: str, runs: Sequence[Mapping[str, Any]],
                   checks: Sequence[Mapping[str, Any]], declared: CaseDeclaration | None,
                   styles: Mapping[str, tuple[str, str]]) -> tuple[list[plots.Figure], int]:
    """One figure per (sweep, observable): the engines' values, the per-variant references of
    the theory checks, and the curves the case declares across the sweep; its title names the
    fixed parameters that tell it from the other sweeps of its parameter. Returns the figures
    and how many two-variant sweeps were not drawn because their points are on longer ones."""
    figs = []
    theory = {(c["variant"], c["observable"]): c.get("reference") for c in checks
              if c.get("reference_kind") == "theory"}
    sweeps = find_sweeps(runs)
    covered = _covered_pairs(sweeps)
    drawn = [(k, sw) for k, sw in enumerate(sweeps) if k not in covered]
    labels = sweep_labels([sw for _, sw in drawn],
                          ordered(n for r in runs for n in (r.get("params") or {})))
    for (k, sw), label in zip(drawn, labels, strict=True):
        p = sw["param"]
        fixed_text = ", ".join(f"{n}={fmt_num(v)}" for n, v in label.items())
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
            figs.append(plots.sweep_figure(f"{slug(case)}-sweep{k}-{slug(obs)}", case, p, obs,
                                           points, theo, sweep, styles, fixed_text))
    return figs, len(covered)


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
    cells, pair_cells = matrix(summary), pair_matrix(summary)
    pairs = pairs_of(engines)
    case_names = cases_of(summary)
    matrix_rows = [{"case": case, "id": slug(case),
                    "cells": [_cell_view(cells.get((case, e))) for e in engines],
                    "pairs": [_cell_view(pair_cells.get((case, pr))) for pr in pairs]}
                   for case in case_names]
    # Pairs no case compared (an engine that ran nothing) are left out of the pair matrix.
    shown = [k for k, pr in enumerate(pairs) if any((c, pr) in pair_cells for c in case_names)]
    for row in matrix_rows:
        row["pairs"] = [row["pairs"][k] for k in shown]
    pairs = [pairs[k] for k in shown]
    total = verdict_counts(summary["checks"])

    scenes_in: dict[str, dict[str, Any]] = {}
    cases = []
    for case in case_names:
        runs = [r for r in summary["runs"] if r["case"] == case]
        checks = [c for c in summary["checks"] if c["case"] == case]
        # a published score's rows name a figure (a group of runs), not a variant
        variants = ordered([r["variant"] for r in runs]
                           + [c["variant"] for c in checks if check_family(c) != "published"])
        rep = "default" if "default" in variants else (variants[0] if variants else "—")
        rep_run = next((r for r in runs if r["variant"] == rep), runs[0] if runs else None)
        declared = declarations.get(case)
        notes = declared.notes if declared else Notes("The results carry no declaration of "
                                                      "this case (written by an older version).")
        scenario = _scenario_for([r for r in runs if r["variant"] == rep] + runs, out_dir)
        if scenario is not None:
            scenes_in[slug(case)] = scenario

        base = {r["engine"]: r.get("native_parameters") or {} for r in runs
                if r["variant"] == rep}
        native = []
        for v in variants:
            vr = [r for r in runs if r["variant"] == v]
            if not vr:
                continue
            native.append({"variant": v, "rep": rep, "changed": v != rep, "engines": [
                {"engine": r["engine"], "version": r.get("engine_version") or "",
                 "status": r["status"],
                 **_native_rows(r, None if v == rep else base.get(r["engine"]))} for r in vr]})

        figure_groups = []
        paper = [f for f in (plots.paper_figure(case, d, styles)
                             for d in (declared.figures if declared else ())) if f is not None]
        if paper:
            figure_groups.append({"title": "every engine over the reference curves (a paper's "
                                           "published data or the case's closed forms)",
                                  "figures": paper})
        plot_variants = [v for v in [rep] + [v for v in variants if v != rep]][:MAX_VARIANT_PLOTS]
        for v in plot_variants:
            loaded = _load_runs([r for r in runs if r["variant"] == v], out_dir)
            figs = plots.variant_figures(f"{slug(case)}-{slug(v)}", loaded,
                                         declared.variant(v) if declared else None, styles)
            if figs:
                figure_groups.append({"title": f"variant {v}", "figures": figs})
        sweep_figs, covered = _sweep_figures(case, runs, checks, declared, styles)
        if sweep_figs:
            figure_groups.append({
                "title": "sweeps (variants differing in one parameter)"
                         + (f"; {covered} comparisons of two variants whose points all lie on "
                            f"the longer sweeps are not drawn again" if covered else ""),
                "figures": sweep_figs})
        skipped = len(variants) - len(plot_variants)
        families = []
        theory_rows = table_order(c for c in checks if check_family(c) == "theory")
        if theory_rows:
            cnt = verdict_counts(theory_rows)
            families.append({"key": "theory", "title": "Against theory", "kind": "checks",
                             "counts_text": counts_text(cnt), "open": True,
                             **_split([_check_view(c) for c in theory_rows],
                                      lambda r: r["verdict"])})
        published_rows = table_order(c for c in checks if check_family(c) == "published")
        if published_rows:
            cnt = verdict_counts(published_rows)
            families.append({"key": "published", "title": "Against published curves (a "
                             "figure's runs: value Σ|y|, reference Σ|y_ref|, the normalised L1 "
                             "error decides)", "kind": "checks",
                             "counts_text": counts_text(cnt),
                             "open": bool(cnt["fail"] or cnt["error"]),
                             **_split([_check_view(c) for c in published_rows],
                                      lambda r: r["verdict"])})
        for key, title in (("engine", "Between engines: each engine's value and the largest "
                                      "relative difference of any two"),
                           ("curve", "Curve agreement between engines: the largest L2 error "
                                     "of any two (a curve's value is its peak)")):
            agreed = agreement_rows([c for c in checks if check_family(c) == key], engines)
            if agreed:
                cnt = {v: sum(a.counts.get(v, 0) for a in agreed) for v in VERDICTS}
                agreed = sorted(agreed, key=lambda a: TABLE_ORDER.index(a.verdict))
                families.append({"key": key, "title": title, "kind": "agreement",
                                 "counts_text": f"engine pairs, each once: {counts_text(cnt)}",
                                 "open": bool(cnt["fail"] or cnt["error"]),
                                 **_split([_agreement_view(a, engines) for a in agreed],
                                          lambda r: r["verdict"])})
        cases.append({
            "name": case, "id": slug(case), "physics": notes.physics,
            "formula": notes.formula, "rep_variant": rep, "variants": variants,
            "params": [(k, fmt_num(x, 10)) for k, x in ((rep_run or {}).get("params") or {}
                                                       ).items()],
            "native": native, "figure_groups": figure_groups,
            "plot_note": (f"Per-variant plots are shown for {len(plot_variants)} of "
                          f"{len(variants)} variants; the sweep plots cover the rest."
                          if skipped > 0 else ""),
            "families": families,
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
            c["scene_uri"] = plots.optimise_uri(uri)
            c["scene_note"] = (f"Spheres (grey: fixed, orange: loaded), walls, bonds and initial "
                               f"velocities (blue), gravity (black) of variant {c['rep_variant']};"
                               f" drawn with {how}.")

    env = jinja2.Environment(autoescape=True, undefined=jinja2.StrictUndefined)
    env.filters["status_class"] = _status_class
    tables = env.from_string(_template_text("check_table.j2")).module
    pitfall_table = pitfall_rows(summary)
    problems = [_check_view(c) for c in table_order(
        c for c in summary["checks"] if c["verdict"] in ("fail", "error"))]
    return env.from_string(_template_text("report.html.j2")).render(
        css=_template_text("report.css"), engines=engines, n_runs=len(summary["runs"]),
        n_checks=len(summary["checks"]), total_text=counts_text(total),
        written=time.strftime("%Y-%m-%d %H:%M:%S"), accuracy=_accuracy_view(summary),
        published=_published_view(summary, engines),
        pitfalls=pitfall_groups(pitfall_table), pitfalls_lead=pitfalls_lead(pitfall_table),
        matrix_rows=matrix_rows, pairs=["–".join(pr) for pr in pairs], cases=cases,
        problems=problems, check_table=tables.check_table, family_tables=tables.family,
        verdicts=VERDICTS)
