"""Two results of the same suite side by side (``workbench compare BASE NEW``): runs matched by
(case, variant, engine), each observable's change from BASE to NEW judged against the case's
tolerance for it (the tolerance of the theory check, else of the cross-engine check, of that
observable in NEW, else in BASE), as rows, a Markdown table, JSON and JUnit.

A row's verdict: ``pass`` (moved within the tolerance), ``fail`` (moved beyond it, a value lost,
or a run whose status changed from ``ok``), ``not-comparable`` (a run or an observable in one of
the two only, no value in either, or no tolerance to judge by), with the reason.

The published-curve scores (a figure's runs against a published curve, comparisons.published)
are compared too, by their normalised L1 error: ``fail`` when it changed by more than the
score's tolerance, or when the score passed in BASE and fails in NEW.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any
from xml.sax.saxutils import escape, quoteattr

from .checks import errors
from .pairwise import finite_number as _finite
from .pairwise import is_published

#: the keys of one comparison row, in order
COLUMNS = ("case", "variant", "engine", "observable", "base", "new", "abs_change", "rel_change",
           "tolerance", "tolerance_kind", "verdict", "reason")


def _runs(summary: Mapping[str, Any]) -> dict[tuple[str, str, str], Mapping[str, Any]]:
    return {(r["case"], r["variant"], r["engine"]): r for r in summary.get("runs") or ()}


def _tolerances(summary: Mapping[str, Any]) -> dict[tuple, tuple[float, str]]:
    """(case, variant, engine, observable) -> (tolerance, kind): the theory check's, else the
    first cross-engine check's."""
    out: dict[tuple, tuple[float, str]] = {}
    for c in summary.get("checks") or ():
        tol = _finite(c.get("tolerance"))
        if tol is None:
            continue
        key = (c["case"], c["variant"], c["engine"], c["observable"])
        theory = str(c.get("reference_kind", "")).startswith("theory")
        if theory or key not in out:
            out[key] = (tol, c.get("tolerance_kind") or "rel")
    return out


def _row(key, obs, base, new, tolerance, verdict, reason, changes=(math.nan, math.nan)):
    case, variant, engine = key
    tol, kind = tolerance if tolerance else (None, None)
    return dict(zip(COLUMNS, (case, variant, engine, obs, base, new,
                              _finite(changes[0]), _finite(changes[1]), tol, kind, verdict,
                              reason), strict=True))


def compare_summaries(base: Mapping[str, Any], new: Mapping[str, Any]) -> list[dict[str, Any]]:
    """One row per (case, variant, engine, observable) of either summary (module docstring)."""
    base_runs, new_runs = _runs(base), _runs(new)
    tolerances = {**_tolerances(base), **_tolerances(new)}
    rows = []
    for key in dict.fromkeys([*base_runs, *new_runs]):
        b, n = base_runs.get(key), new_runs.get(key)
        if b is None or n is None:
            where = "NEW" if b is None else "BASE"
            rows.append(_row(key, "", None, None, None, "not-comparable",
                             f"the run is only in {where}"))
            continue
        if b.get("status") == "ok" and n.get("status") != "ok":
            rows.append(_row(key, "", None, None, None, "fail",
                             f"status ok in BASE, {n.get('status')} in NEW: "
                             f"{n.get('reason') or ''}".strip()))
            continue
        b_obs, n_obs = b.get("observables") or {}, n.get("observables") or {}
        for obs in dict.fromkeys([*b_obs, *n_obs]):
            x, y = _finite(b_obs.get(obs)), _finite(n_obs.get(obs))
            tol = tolerances.get((*key, obs))
            if x is None and y is None:
                rows.append(_row(key, obs, x, y, tol, "not-comparable", "no value in either"))
            elif y is None:
                rows.append(_row(key, obs, x, y, tol, "fail",
                                 f"BASE measured {x:.6g}, NEW gives no value"))
            elif x is None:
                rows.append(_row(key, obs, x, y, tol, "not-comparable", "new in NEW"))
            elif tol is None:
                rows.append(_row(key, obs, x, y, tol, "not-comparable",
                                 "no tolerance for this observable in either summary",
                                 errors(y, x)))
            else:
                change = errors(y, x)
                moved = change[1] if tol[1] == "rel" else change[0]
                verdict = "pass" if moved <= tol[0] else "fail"
                reason = "" if verdict == "pass" else (
                    f"moved {moved:.3g} ({tol[1]}) beyond the tolerance {tol[0]:g}: "
                    f"{x:.6g} -> {y:.6g}")
                rows.append(_row(key, obs, x, y, tol, verdict, reason, change))
    return rows + _published_rows(base, new)


def _scores(summary: Mapping[str, Any]) -> dict[tuple, Mapping[str, Any]]:
    return {(c["case"], c["variant"], c["engine"], c["observable"]): c
            for c in summary.get("checks") or () if is_published(c)}


def _published_rows(base: Mapping[str, Any], new: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The published-curve scores (comparisons.published), matched by (case, figure, engine,
    observable): BASE and NEW are their normalised L1 errors. A score moved when its error
    changed by more than its tolerance, or when it passed in BASE and fails in NEW."""
    b_scores, n_scores = _scores(base), _scores(new)
    rows = []
    for key in dict.fromkeys([*b_scores, *n_scores]):
        b, n = b_scores.get(key), n_scores.get(key)
        run, obs = key[:3], key[3]
        if b is None or n is None:
            rows.append(_row(run, obs, None, None, None, "not-comparable",
                             f"the score is only in {'NEW' if b is None else 'BASE'}"))
            continue
        x, y = _finite(b.get("rel_error")), _finite(n.get("rel_error"))
        tol = _finite(n.get("tolerance"))
        tolerance = None if tol is None else (tol, "abs")
        if x is None or y is None or tol is None:
            rows.append(_row(run, obs, x, y, tolerance, "not-comparable",
                             "no error or no tolerance in one of the two"))
            continue
        change = errors(y, x)
        regressed = b["verdict"] == "pass" and n["verdict"] == "fail"
        verdict = "fail" if regressed or change[0] > tol else "pass"
        reason = "" if verdict == "pass" else (
            f"normalised L1 error {x:.3g} -> {y:.3g}"
            + (", from pass to fail" if regressed else f", moved beyond the tolerance {tol:g}"))
        rows.append(_row(run, obs, x, y, tolerance, verdict, reason, change))
    return rows


def any_moved(rows: Sequence[Mapping[str, Any]]) -> bool:
    return any(r["verdict"] == "fail" for r in rows)


def _g(x: Any) -> str:
    return "" if x is None else f"{x:.6g}" if isinstance(x, float) else str(x)


def markdown(rows: Sequence[Mapping[str, Any]], base: str, new: str) -> str:
    """The rows that changed beyond their tolerance first, then a count of the rest."""
    moved = [r for r in rows if r["verdict"] == "fail"]
    counts = {v: sum(r["verdict"] == v for r in rows) for v in ("fail", "pass",
                                                                 "not-comparable")}
    lines = [f"# compare {base} -> {new}", "",
             f"{counts['fail']} moved beyond the tolerance, {counts['pass']} within it, "
             f"{counts['not-comparable']} not comparable.", ""]
    if moved:
        lines += ["| case | variant | engine | observable | BASE | NEW | change | tolerance "
                  "| reason |", "|---|---|---|---|---|---|---|---|---|"]
        for r in moved:
            change = r["rel_change"] if r["tolerance_kind"] == "rel" else r["abs_change"]
            lines.append(f"| {r['case']} | {r['variant']} | {r['engine']} | {r['observable']} "
                         f"| {_g(r['base'])} | {_g(r['new'])} | {_g(change)} "
                         f"| {_g(r['tolerance'])} {r['tolerance_kind'] or ''} | {r['reason']} |")
    return "\n".join(lines) + "\n"


def junit(rows: Sequence[Mapping[str, Any]]) -> str:
    """One test case per row: ``fail`` a failure, ``not-comparable`` skipped with the reason."""
    fails = sum(r["verdict"] == "fail" for r in rows)
    skips = sum(r["verdict"] == "not-comparable" for r in rows)
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<testsuite name="workbench-compare" tests="{len(rows)}" failures="{fails}" '
           f'skipped="{skips}">']
    for r in rows:
        name = quoteattr(f"{r['observable'] or 'run'}")
        classname = quoteattr(f"{r['case']}-{r['variant']}-{r['engine']}".replace(".", "_"))
        out.append(f"  <testcase classname={classname} name={name} time=\"0\">")
        if r["verdict"] == "fail":
            out.append(f"    <failure message={quoteattr(r['reason'])}>"
                       f"{escape(r['reason'])}</failure>")
        elif r["verdict"] == "not-comparable":
            out.append(f"    <skipped message={quoteattr(r['reason'])}/>")
        out.append("  </testcase>")
    out.append("</testsuite>")
    return "\n".join(out) + "\n"
