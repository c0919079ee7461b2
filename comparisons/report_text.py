"""The plain-text summary ``workbench run`` prints after its runs: a table of the runs, one line
per failing observable, and why checks were ``unsupported`` or ``not-comparable``.

It is what a user reads in a terminal before (or instead of) opening the report, so it shows
every variant name in full, numbers with the reports' formatting (:mod:`comparisons.summary_view`)
and each fact once: a failing observable checked against several references that disagree in
the same way is one line, and a reason shared by many checks is one line with a count and a
short list of where it applies.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from .summary_view import check_family, counts_text, fmt_num, fmt_rel, fmt_tol, verdict_counts

#: Variant names longer than this wrap at their commas (a name is never cut).
VARIANT_WIDTH = 60
#: Verdicts whose reasons are listed after the table (they do not fail, so nothing else says why).
EXPLAINED_VERDICTS = ("unsupported", "not-comparable")
#: At most this many (case, engine) places, variants per place and reasons per verdict are
#: named; the rest are counted.
MAX_PLACES, MAX_VARIANTS, MAX_REASONS = 4, 3, 10


def summary_lines(summary: Mapping[str, Any]) -> list[str]:
    """The whole text: the run table, the FAIL lines, the reasons."""
    return run_table(summary) + failure_lines(summary) + reason_lines(summary)


# --- the run table ------------------------------------------------------------------------
def wrap_variant(name: str, width: int = VARIANT_WIDTH) -> list[str]:
    """``name`` in lines of at most ``width`` characters, broken after its commas (between
    ``parameter=value`` items); an item longer than ``width`` stays whole. The lines joined
    give back ``name``."""
    if len(name) <= width:
        return [name]
    items = name.split(",")
    lines, line = [], ""
    for k, item in enumerate(items):
        piece = item + ("," if k < len(items) - 1 else "")
        if line and len(line) + len(piece) > width:
            lines.append(line)
            line = piece
        else:
            line += piece
    lines.append(line)
    return lines


def run_table(summary: Mapping[str, Any], width: int = VARIANT_WIDTH) -> list[str]:
    """One row per run (case, variant, engine, status, its checks' verdict counts); columns as
    wide as their longest entry; a variant name longer than ``width`` is continued on the next
    lines (:func:`wrap_variant`), so the variant column is at most ``width`` wide unless a
    single ``parameter=value`` item is longer."""
    runs = {(r["case"], r["variant"], r["engine"]): r["status"] for r in summary["runs"]}
    checks: dict[tuple, list[Mapping[str, Any]]] = {}
    for c in summary["checks"]:
        checks.setdefault((c["case"], c["variant"], c["engine"]), []).append(c)
    rows = [(case, variant, engine, status,
             counts_text(verdict_counts(checks.get((case, variant, engine), []))))
            for (case, variant, engine), status in runs.items()]
    header = ("case", "variant", "engine", "status", "checks")
    wrapped = {v: wrap_variant(v, width) for _, v, *_ in rows}
    w_variant = max([len(ln) for lines in wrapped.values() for ln in lines] + [len(header[1])])
    widths = [max([len(row[k]) for row in rows] + [len(header[k])]) for k in (0, 2, 3)]
    w_case, w_engine, w_status = widths

    def line(case, variant, engine, status, counts):
        return (f"{case:{w_case}s} {variant:{w_variant}s} {engine:{w_engine}s} "
                f"{status:{w_status}s} {counts}").rstrip()

    out = ["", line(*header)]
    for case, variant, engine, status, counts in rows:
        first, *rest = wrapped[variant]
        out.append(line(case, first, engine, status, counts))
        out += [line("", more, "", "", "") for more in rest]
    return out


# --- failures -----------------------------------------------------------------------------
def _error_text(c: Mapping[str, Any]) -> str | None:
    """``rel error 5.000 % > tolerance 0.500 %`` (the error the tolerance applies to), or None
    when the check has no such number (a value not measured, a status compared)."""
    family = check_family(c)
    if c.get("tolerance_kind") == "abs":
        err = c.get("abs_error")
        text = None if err is None else f"abs error {fmt_num(err, 4)}"
    else:
        err = c.get("rel_error")
        label = {"curve": "L2 error", "published": "L1 error"}.get(family, "rel error")
        text = None if err is None else f"{label} {fmt_rel(err)}"
    return None if text is None else f"{text} > tolerance {fmt_tol(c)}"


def failure_lines(summary: Mapping[str, Any]) -> list[str]:
    """One ``FAIL`` line per failing (case, variant, engine, observable): the value once, then
    each reference it fails against; references failed with the same reference value and error
    are named together. The reason is shown only where no number says it (a value not
    measured, a run that should have blown up), since the other reasons restate the numbers."""
    groups: dict[tuple, list[Mapping[str, Any]]] = {}
    for c in summary["checks"]:
        if c["verdict"] == "fail":
            groups.setdefault((c["case"], c["variant"], c["engine"], c["observable"]),
                              []).append(c)
    lines = []
    for (case, variant, engine, observable), rows in groups.items():
        by_text: dict[tuple[str, str], list[str]] = {}
        for c in rows:
            curve = check_family(c) in ("curve", "published")
            # a curve row's value and reference are the curves' peaks (a published score's,
            # their sums), not what was judged
            ref = "" if curve or c.get("reference") is None else f" {fmt_num(c['reference'])}"
            detail = _error_text(c) or " ".join(str(c.get("reason") or "failed").split())
            by_text.setdefault((ref, detail), []).append(str(c["reference_kind"]))
        value = rows[0].get("value")
        shown = "" if check_family(rows[0]) in ("curve", "published") or value is None \
            else f" = {fmt_num(value)}"
        against = "; ".join(f"vs {', '.join(kinds)}{ref}: {detail}"
                            for (ref, detail), kinds in by_text.items())
        lines.append(f"FAIL {case} {variant} {engine} {observable}{shown}: {against}")
    return lines


# --- reasons ------------------------------------------------------------------------------
def _places_text(places: Mapping[tuple[str, str], Sequence[str]]) -> str:
    """``case on engine (variant, ...)`` for the first places, the rest counted."""
    parts = []
    for (case, engine), variants in list(places.items())[:MAX_PLACES]:
        shown = ", ".join(variants[:MAX_VARIANTS])
        more = len(variants) - MAX_VARIANTS
        if more > 0:
            shown += f" and {more} more variant{'s' if more > 1 else ''}"
        parts.append(f"{case} on {engine} ({shown})")
    more = len(places) - MAX_PLACES
    if more > 0:
        parts.append(f"and {more} more case/engine pair{'s' if more > 1 else ''}")
    return "; ".join(parts)


def _count_text(n_runs: int, n_checks: int) -> str:
    parts = [f"{n} {word}{'s' if n != 1 else ''}"
             for n, word in ((n_runs, "run"), (n_checks, "check")) if n]
    return ", ".join(parts)


def _explained(summary: Mapping[str, Any]) -> Iterable[tuple[str, str, str, Mapping]]:
    """(verdict, kind, reason, row) of every run with an explained status and every check with
    an explained verdict; kind is ``run`` or ``check``."""
    for r in summary["runs"]:
        if r["status"] in EXPLAINED_VERDICTS:
            yield r["status"], "run", r.get("reason") or "", r
    for c in summary["checks"]:
        if c["verdict"] in EXPLAINED_VERDICTS:
            yield c["verdict"], "check", c.get("reason") or "", c


def reason_lines(summary: Mapping[str, Any]) -> list[str]:
    """Per explained verdict, each distinct reason once: how many runs and checks it concerns
    and which (case, engine) pairs with which variants (the first few named, the rest
    counted)."""
    groups: dict[str, dict[str, dict[str, Any]]] = {v: {} for v in EXPLAINED_VERDICTS}
    for verdict, kind, reason, row in _explained(summary):
        reason = " ".join(reason.split()) or "(no reason given)"
        g = groups[verdict].setdefault(reason, {"run": 0, "check": 0, "places": {}})
        g[kind] += 1
        variants = g["places"].setdefault((row["case"], row["engine"]), [])
        if row["variant"] not in variants:
            variants.append(row["variant"])
    lines = []
    for verdict, reasons in groups.items():
        if not reasons:
            continue
        n_runs = sum(g["run"] for g in reasons.values())
        n_checks = sum(g["check"] for g in reasons.values())
        lines.append(f"Reasons for {verdict} ({_count_text(n_runs, n_checks)}):")
        for reason, g in list(reasons.items())[:MAX_REASONS]:
            lines.append(f"  {reason} — {_count_text(g['run'], g['check'])}: "
                         f"{_places_text(g['places'])}")
        more = len(reasons) - MAX_REASONS
        if more > 0:
            lines.append(f"  and {more} more reason{'s' if more > 1 else ''} (report.md lists "
                         "every check)")
    return lines
