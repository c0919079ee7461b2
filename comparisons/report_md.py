"""``report.md``: first the accuracy table (:func:`comparisons.accuracy.accuracy_rows`: per case
and observable each engine's error against theory and the spread between engines), then the
summary matrices (each engine against theory; each pair of engines once), the failures, and per
case its runs, native parameters and checks (failures, passes, then — collapsed — what was not
comparable or unsupported)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .accuracy import AccuracyRow, Error, accuracy_rows, worse_than_default
from .pairwise import finite_number
from .pitfalls import pitfall_rows, pitfalls_markdown
from .published import published_table
from .summary_view import (
    NOT_JUDGED,
    Cell,
    cases_of,
    cell_parts,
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

#: How the Markdown marks an error's grade (HTML colours it): well inside the tolerance, within
#: it, beyond it.
GRADE_MARKS = {"good": "✓✓", "within": "✓", "beyond": "✗", "none": ""}


def _md_cell(x: Any) -> str:
    """A table cell: one line, pipes escaped, and <, >, & as entities, so that text from an
    engine's output (an error line, a path) is shown, never interpreted as HTML."""
    text = str(x).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    return text.replace("|", "\\|").replace("\n", " ")


def _md_table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in rows]
    return lines


def _error_text(e: Error | None, label: str) -> str:
    if e is None:
        return ""
    where = "" if (e.variant == "default" and label == "default") or not e.value else \
        f" at `{e.variant}`"
    pair = f" ({'–'.join(e.pair)})" if e.pair and e.value > 0 else ""
    return (f"{label} {fmt_error(e.value, e.tolerance_kind)} {GRADE_MARKS[e.grade]}{pair}"
            f"{where}").replace("  ", " ")


def _accuracy_cells(row: AccuracyRow) -> list[str]:
    cells = []
    for a in row.engines:
        parts = [_error_text(a.default, "default"),
                 _error_text(worse_than_default(a.default, a.worst),
                             f"worst of {a.variants} variant{'s' if a.variants != 1 else ''}:")]
        cells.append("; ".join(p for p in parts if p) or a.note or "—")
    spread = [_error_text(row.spread_default, "default"),
              _error_text(worse_than_default(row.spread_default, row.spread), "worst")]
    tol = "" if row.tolerance is None else fmt_tol({"tolerance": row.tolerance,
                                                     "tolerance_kind": row.tolerance_kind})
    return [row.case, row.observable, tol, *cells, "; ".join(p for p in spread if p) or "—"]


def _published_cell(check: Mapping[str, Any] | None) -> str:
    if check is None:
        return "—"
    error = finite_number(check.get("rel_error"))
    mark = {"pass": "✓", "fail": "✗"}.get(check["verdict"], check["verdict"])
    return f"{'—' if error is None else fmt_rel(error)} {mark}"


def _cell_text(cell: Cell | None) -> str:
    if cell is None:
        return "—"
    return f"**{cell.verdict}**: " + ", ".join(text for _, text in cell_parts(cell))


def markdown(summary: Mapping[str, Any], out_dir: Path) -> str:
    cases, engines = cases_of(summary), engines_of(summary)
    cells, pair_cells = matrix(summary), pair_matrix(summary)
    total = verdict_counts(summary["checks"])
    lines = ["# DEM workbench report", "",
             f"{len(summary['runs'])} runs, {len(summary['checks'])} check rows: "
             f"{counts_text(total)}.", "", '<a id="accuracy"></a>', "",
             "## Accuracy: who is right, by how much", "",
             "Each engine's error against theory per case and observable (relative; Δ in "
             "the observable's unit where the tolerance is absolute): the default variant's, "
             "and the worst over the variants it ran (named). "
             "✓✓ below 10 % of the tolerance, ✓ within it, ✗ beyond it. The last column is "
             "the largest difference between any two engines (likewise relative or Δ). Pitfall "
             "demonstrations are not counted.", ""]
    lines += _md_table(["case", "observable", "tolerance", *engines, "spread between engines"],
                       [_accuracy_cells(row) for row in accuracy_rows(summary)])
    published = published_table(summary)
    if published:
        lines += ["", '<a id="published"></a>', "", "### Against published curves", "",
                  "Each engine's points of a paper's figure against the published curve, scored "
                  "as the source scores them: the normalised L1 error Σ|y − y_ref| / Σ|y_ref| "
                  "against the source's tolerance. An informative curve is one a correct solver "
                  "need not meet: it never fails.", ""]
        lines += _md_table(["case", "figure", "curve", "tolerance", *engines],
                           [[p["case"], p["figure"], p["label"]
                             + (" (informative)" if p["informative"] else ""),
                             fmt_rel(p["tolerance"]),
                             *[_published_cell(p["rows"].get(e)) for e in engines]]
                            for p in published])
    pitfalls = pitfalls_markdown(pitfall_rows(summary))
    if pitfalls:
        lines += ["", '<a id="pitfalls"></a>', "", pitfalls.rstrip("\n")]
    lines += ["", '<a id="summary"></a>', "", "## Summary matrix", "",
              "Against theory: each engine's own runs only; a cell fails when a check failed, "
              "passes when its checks passed, with what could not be judged and the variants "
              "the engine could not run beside it.", ""]
    lines += _md_table(["case"] + engines,
                       [[case] + [_cell_text(cells.get((case, e))) for e in engines]
                        for case in cases])
    pairs = [pr for pr in pairs_of(engines) if any((c, pr) in pair_cells for c in cases)]
    if pairs:
        lines += ["", "Between engines: each pair once per variant and observable (scalars "
                      "and curves).", ""]
        lines += _md_table(["case"] + ["–".join(pr) for pr in pairs],
                           [[case] + [_cell_text(pair_cells.get((case, pr))) for pr in pairs]
                            for case in cases])
    fails = [c for c in summary["checks"] if c["verdict"] in ("fail", "error")]
    if fails:
        lines += ["", "## Failures and errors", ""]
        lines += _md_table(["case", "variant", "engine", "observable", "reference", "value",
                            "reference value", "rel. error", "tolerance", "verdict", "reason"],
                           [_check_cells(c) for c in fails])
    for case in cases:
        lines += ["", f"## {case}", ""]
        runs = [r for r in summary["runs"] if r["case"] == case]
        if runs:
            lines += ["### Runs", ""]
            lines += _md_table(["variant", "engine", "version", "status", "reason", "run"],
                               [[r["variant"], r["engine"], r.get("engine_version") or "—",
                                 r["status"], r.get("reason") or "",
                                 (f"[{link}]({link})" if (link := run_link(r, out_dir))
                                  else r.get("run_dir") or "—")] for r in runs])
            lines += ["", "### Native parameters (what each engine was given)", ""]
            for variant in ordered(r["variant"] for r in runs):
                lines += [f"Variant `{variant}`:", ""]
                lines += _md_table(["engine", "parameter", "value"],
                                   [[r["engine"], k, fmt_num(v, 10)]
                                    for r in runs if r["variant"] == variant
                                    for k, v in (r.get("native_parameters") or {}).items()]
                                   or [["—", "—", "—"]])
                lines.append("")
        checks = table_order(c for c in summary["checks"] if c["case"] == case)
        header = ["variant", "engine", "observable", "reference", "value", "reference value",
                  "rel. error", "tolerance", "verdict", "reason"]
        judged = [c for c in checks if c["verdict"] not in NOT_JUDGED]
        rest = [c for c in checks if c["verdict"] in NOT_JUDGED]
        lines += ["### Checks", "", counts_text(verdict_counts(checks)) + ".", ""]
        if judged:
            lines += _md_table(header, [_check_cells(c)[1:] for c in judged])
        if rest:
            lines += ["", f"<details><summary>{len(rest)} rows not judged "
                          f"({counts_text(verdict_counts(rest))})</summary>", ""]
            lines += _md_table(header, [_check_cells(c)[1:] for c in rest])
            lines += ["", "</details>"]
    return "\n".join(lines) + "\n"


def _check_cells(c: Mapping[str, Any]) -> list[str]:
    return [c["case"], c["variant"], c["engine"], c["observable"], c["reference_kind"],
            fmt_num(c.get("value")), fmt_num(c.get("reference")), fmt_rel(c.get("rel_error")),
            fmt_tol(c), c["verdict"], c.get("reason") or ""]
