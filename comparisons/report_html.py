"""``report.html``: one self-contained page (inline CSS, images as base64 PNG, no scripts, no
network), readable straight from disk.

Order: the summary matrix (case × engine, coloured by the worst verdict, counts per verdict),
failures first; then per case: the physics in a few lines with the formula, the parameters, the
native-parameter translation per engine, a 3D picture of the scenario at t = 0, the plots
(every engine overlaid on theory; sweeps grouped into one plot per observable), the checks,
and relative links to every run directory.
"""

from __future__ import annotations

import json
import re
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import jinja2

from . import plots
from .curves import read_scenario, read_table, resolve_run_dir
from .pairwise import finite_number
from .report import (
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
from .scene3d import render_scenes

#: Per-variant plots are drawn for at most this many variants of a case (sweeps are grouped).
MAX_VARIANT_PLOTS = 3

CASE_NOTES: dict[str, dict[str, str]] = {
    "elastic_impact": {
        "physics": "Two identical spheres approach head-on, each at v (relative speed 2v), or "
                   "one sphere hits a rigid wall at v. Without damping the Hertz contact is a "
                   "nonlinear elastic spring: the sphere comes back at the speed it arrived, "
                   "and the force–time curve is symmetric about its peak at t_c/2.",
        "formula": "F = 4/3 E* √R* δ^{3/2};  δ_max = (15 m* v² / (16 E* √R*))^{2/5};  "
                   "F_max = 4/3 E* √R* δ_max^{3/2};  t_c = 2.868 (m*² / (R* E*² v))^{1/5}",
    },
    "restitution_drop": {
        "physics": "A sphere falls onto a wall. The dashpot is set from the restitution e by the "
                   "damping law; the measured e is the normal speed at the interpolated end of "
                   "the first contact over that at its start. With the force clamped at zero "
                   "(no attraction) the standard law rebounds too fast; clamp_corrected inverts "
                   "the clamped restitution so every engine hits e.",
        "formula": "standard: ζ(e) = −ln e / √(π² + ln² e), c_n = 2√(5/6) ζ √(m* S_n) (Hertz), "
                   "2 ζ √(m* k_n) (Hooke); clamped standard 0.5 → 0.5503; valid while "
                   "g·t_c / v_impact ≤ 5·10⁻⁴",
    },
    "friction_slope": {
        "physics": "A sphere starts at rest on a flat wall under tilted gravity. It rolls "
                   "without slip while the friction it needs, 2/7 m g sin θ, is available; "
                   "otherwise it slides and spins up.",
        "formula": "a = 5/7 g sin θ  if tan θ ≤ 3.5 μ;   a = g (sin θ − μ cos θ) otherwise "
                   "(α = 5/2 μ g cos θ / R)",
    },
    "bonded_beam_break": {
        "physics": "A straight chain of N spheres joined by parallel bonds (Potyondy & Cundall "
                   "2004), root clamped. The tip force ramps up, is held until the motion has "
                   "died out (tip deflection), then ramps on until the first bond breaks.",
        "formula": "δ_tip = P (N L_b)³ / (3 E I) · (1 − 1/(4N²)) + N P / (G A / L_b);  "
                   "tension: F_break = σ_c A;  bending: σ = F_n/A + |M| R̄ / I ≥ σ_c at the root",
    },
}

CSS = """
body{font-family:system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;margin:0;color:#1d2433;
background:#f6f7f9;line-height:1.4}
header{background:#1d2433;color:#fff;padding:14px 24px}header h1{margin:0;font-size:22px}
header p{margin:4px 0 0;color:#c9d1e0;font-size:13px}
main{padding:8px 24px 40px;max-width:1500px}
section{background:#fff;border:1px solid #dde1e8;border-radius:6px;padding:12px 18px;margin:16px 0}
h2{margin:4px 0 10px;font-size:19px}h3{font-size:15px;margin:14px 0 6px}
table{border-collapse:collapse;font-size:12.5px;margin:4px 0 8px}
th,td{border:1px solid #d5dae3;padding:3px 7px;text-align:left;vertical-align:top}
th{background:#eef1f6}td.num{text-align:right;font-variant-numeric:tabular-nums}
.v-pass{background:#d8f3dc}.v-fail{background:#ffccd0}.v-error{background:#e6c8f0}
.v-not-comparable{background:#fff1c2}.v-unsupported{background:#e4e6ea}.v-none{background:#fff}
.badge{display:inline-block;border-radius:3px;padding:0 5px;margin:1px;font-size:11.5px;
border:1px solid #0002}
table.matrix td{min-width:150px}table.matrix td.cell b{display:block;font-size:13px}
.formula{font-family:'DejaVu Serif',Georgia,serif;background:#f3f5fa;border-left:3px solid #6b7fb3;
padding:6px 10px;margin:6px 0}
.flex{display:flex;flex-wrap:wrap;gap:14px;align-items:flex-start}
figure{margin:0;max-width:560px}figure img{max-width:100%;border:1px solid #e2e5eb}
figcaption{font-size:12px;color:#4a5468}
details>summary{cursor:pointer;font-weight:600;margin:6px 0}
nav a{margin-right:12px}a{color:#2b55b8}.muted{color:#667085;font-size:12px}
"""

TEMPLATE = r"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>DEM workbench report</title><style>{{ css }}</style></head>
<body>
<header><h1>DEM workbench report</h1>
<p>{{ n_runs }} runs on {{ engines|join(', ') }} · {{ n_checks }} checks: {{ total_text }}
· written {{ written }}</p></header>
<main>
<section id="summary">
<h2>Summary matrix</h2>
<p class="muted">Cells: verdict counts over all checks of a case on an engine (against theory,
against each other engine, and curve agreement); the colour is the worst verdict.</p>
<table class="matrix" id="summary-matrix"><tr><th>case</th>
{% for e in engines %}<th>{{ e }}</th>{% endfor %}</tr>
{% for row in matrix_rows %}<tr><th><a href="#case-{{ row.id }}">{{ row.case }}</a></th>
{% for cell in row.cells %}<td class="cell v-{{ cell.worst or 'none' }}">
{% if cell.worst %}<b>{{ cell.worst }}</b>{% for v, n in cell.counts %}
<span class="badge v-{{ v }}">{{ n }} {{ v }}</span>{% endfor %}{% else %}—{% endif %}</td>
{% endfor %}</tr>{% endfor %}
<tr><th>all</th><td colspan="{{ engines|length }}">{% for v, n in total_counts %}
<span class="badge v-{{ v }}">{{ n }} {{ v }}</span>{% endfor %}</td></tr>
</table>
{% if problems %}<h3 id="problems">Failures and errors</h3>
{{ check_table(problems, true) }}{% endif %}
<nav>{% for c in cases %}<a href="#case-{{ c.id }}">{{ c.name }}</a>{% endfor %}</nav>
</section>

{% for c in cases %}
<section id="case-{{ c.id }}" class="case">
<h2>{{ c.name }}</h2>
<p>{{ c.physics }}</p>
{% if c.formula %}<div class="formula">{{ c.formula }}</div>{% endif %}
<div class="flex">
<div id="params-{{ c.id }}"><h3>Parameters ({{ c.rep_variant }})</h3>
<table>{% for k, v in c.params %}<tr><th>{{ k }}</th><td class="num">{{ v }}</td></tr>
{% endfor %}</table>
{% if c.variants|length > 1 %}<p class="muted">{{ c.variants|length }} variants:
{{ c.variants|join('; ') }}</p>{% endif %}</div>
<div id="scene-{{ c.id }}"><h3>Scenario at t = 0</h3>
<figure>{% if c.scene_uri %}<img alt="3D view of {{ c.name }}" src="{{ c.scene_uri }}">{% endif %}
<figcaption>{{ c.scene_note }}</figcaption></figure></div>
</div>

<div id="native-{{ c.id }}"><h3>What each engine was given (native parameters)</h3>
{% for nv in c.native %}
{% if c.native|length > 1 %}<details{% if loop.first %} open{% endif %}><summary>variant
{{ nv.variant }}</summary>{% endif %}
<div class="flex">{% for e in nv.engines %}<table><tr><th colspan="2">{{ e.engine }}
{% if e.version %}<span class="muted">{{ e.version }}</span>{% endif %}
<span class="badge v-{{ e.status|status_class }}">{{ e.status }}</span>
</th></tr>
{% for k, v in e.rows %}<tr><td>{{ k }}</td><td class="num">{{ v }}</td></tr>{% endfor %}
{% if not e.rows %}<tr><td colspan="2" class="muted">none recorded</td></tr>{% endif %}
</table>{% endfor %}</div>
{% if c.native|length > 1 %}</details>{% endif %}
{% endfor %}</div>

<div id="plots-{{ c.id }}"><h3>Plots</h3>
{% for group in c.figure_groups %}<h3 class="muted">{{ group.title }}</h3>
<div class="flex">{% for f in group.figures %}<figure id="fig-{{ f.key }}">
<img alt="{{ f.title }}" src="{{ f.uri }}"><figcaption><b>{{ f.title }}.</b> {{ f.caption }}
</figcaption></figure>{% endfor %}</div>{% endfor %}
{% if not c.figure_groups %}<p class="muted">No plottable data (no run directories with
tables).</p>{% endif %}
{% if c.plot_note %}<p class="muted">{{ c.plot_note }}</p>{% endif %}
</div>

<div id="checks-{{ c.id }}"><h3>Checks — {{ c.counts_text }}</h3>
{% for fam in c.families %}
<details{% if fam.open %} open{% endif %} id="checks-{{ c.id }}-{{ fam.key }}">
<summary>{{ fam.title }} ({{ fam.counts_text }})</summary>
{{ check_table(fam.checks, false) }}</details>
{% endfor %}</div>

<div id="runs-{{ c.id }}"><h3>Runs</h3><table><tr><th>variant</th><th>engine</th>
<th>version</th><th>status</th><th>wall [s]</th><th>reason</th><th>run directory</th></tr>
{% for r in c.runs %}<tr><td>{{ r.variant }}</td><td>{{ r.engine }}</td><td>{{ r.version }}</td>
<td class="v-{{ r.status|status_class }}">{{ r.status }}</td>
<td class="num">{{ r.wall }}</td><td>{{ r.reason }}</td>
<td>{% if r.link %}<a href="{{ r.link }}">{{ r.link }}</a>{% else %}{{ r.run_dir }}{% endif %}
</td></tr>
{% endfor %}</table></div>
</section>
{% endfor %}
</main></body></html>
"""

CHECK_TABLE = r"""{% macro check_table(rows, with_case) %}<table class="checks">
<tr>{% if with_case %}<th>case</th>{% endif %}<th>variant</th><th>engine</th><th>observable</th>
<th>reference</th><th>value</th><th>reference value</th><th>abs. error</th><th>rel. error</th>
<th>tolerance</th><th>verdict</th><th>reason</th></tr>
{% for r in rows %}<tr class="v-{{ r.verdict }}" title="{{ r.message }}">
{% if with_case %}<td>{{ r.case }}</td>{% endif %}<td>{{ r.variant }}</td><td>{{ r.engine }}</td>
<td>{{ r.observable }}</td><td>{{ r.reference_kind }}</td><td class="num">{{ r.value }}</td>
<td class="num">{{ r.reference }}</td><td class="num">{{ r.abs_error }}</td>
<td class="num">{{ r.rel_error }}</td><td class="num">{{ r.tolerance }}</td>
<td><b>{{ r.verdict }}</b></td><td>{{ r.reason }}</td></tr>{% endfor %}</table>{% endmacro %}"""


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
def find_sweeps(runs: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Groups of variants of one case that differ in exactly one parameter.

    Returns ``[{"param", "fixed": {...}, "variants": [...]}]`` for every parameter p and every
    setting of the other parameters shared by at least two variants with different values of p.
    """
    params: dict[str, dict[str, Any]] = {}
    for r in runs:
        params.setdefault(r["variant"], dict(r.get("params") or {}))
    if len(params) < 2:
        return []
    names = ordered(k for p in params.values() for k in p)
    sweeps = []
    for p in names:
        groups: dict[str, list[str]] = {}
        for variant, values in params.items():
            rest = {k: v for k, v in values.items() if k != p}
            groups.setdefault(json.dumps(rest, sort_keys=True, default=str), []).append(variant)
        for key, variants in groups.items():
            distinct = {json.dumps(params[v].get(p), default=str) for v in variants}
            if len(variants) >= 2 and len(distinct) == len(variants):
                sweeps.append({"param": p, "fixed": json.loads(key), "variants": variants})
    return sweeps


def _sweep_figures(case: str, runs: Sequence[Mapping[str, Any]],
                   checks: Sequence[Mapping[str, Any]]) -> list[plots.Figure]:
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
            fig = plots.sweep_figure(f"{slug(case)}-sweep{k}-{slug(obs)}", case, p, obs, points,
                                     theo, sw["fixed"])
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
        notes = CASE_NOTES.get(case, {"physics": "No notes for this case yet.", "formula": ""})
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
        plot_variants = [v for v in [rep] + [v for v in variants if v != rep]][:MAX_VARIANT_PLOTS]
        for v in plot_variants:
            loaded = _load_runs([r for r in runs if r["variant"] == v], out_dir)
            refs = {c["observable"]: finite_number(c.get("reference")) for c in checks
                    if c["variant"] == v and c.get("reference_kind") == "theory"
                    and finite_number(c.get("reference")) is not None}
            vparams = next((r.get("params") or {} for r in runs if r["variant"] == v), {})
            figs = plots.variant_figures(f"{slug(case)}-{slug(v)}", loaded, refs, vparams)
            if figs:
                figure_groups.append({"title": f"variant {v}", "figures": figs})
        sweep_figs = _sweep_figures(case, runs, checks)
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
            "name": case, "id": slug(case), "physics": notes["physics"],
            "formula": notes.get("formula", ""), "rep_variant": rep, "variants": variants,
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
    macro = env.from_string(CHECK_TABLE).module.check_table
    problems = [_check_view(c) for c in _sorted_checks(
        [c for c in summary["checks"] if c["verdict"] in ("fail", "error")])]
    return env.from_string(TEMPLATE).render(
        css=CSS, engines=engines, n_runs=len(summary["runs"]), n_checks=len(summary["checks"]),
        total_text=counts_text(total), total_counts=[(v, n) for v, n in total.items() if n],
        written=time.strftime("%Y-%m-%d %H:%M:%S"), matrix_rows=matrix_rows, cases=cases,
        problems=problems, check_table=macro, verdicts=VERDICTS)
