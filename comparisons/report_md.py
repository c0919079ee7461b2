"""``report.md``: the summary matrix, failures first, and per case its runs, native parameters
and checks."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .summary_view import (
    cases_of,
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


def _md_cell(x: Any) -> str:
    """A table cell: one line, pipes escaped, and <, >, & as entities, so that text from an
    engine's output (an error line, a path) is shown, never interpreted as HTML."""
    text = str(x).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    return text.replace("|", "\\|").replace("\n", " ")


def _md_table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in rows]
    return lines


def markdown(summary: Mapping[str, Any], out_dir: Path) -> str:
    cases, engines = cases_of(summary), engines_of(summary)
    cells = matrix(summary)
    total = verdict_counts(summary["checks"])
    lines = ["# DEM workbench report", "",
             f"{len(summary['runs'])} runs, {len(summary['checks'])} checks: "
             f"{counts_text(total)}.", "", "## Summary matrix", "",
             "Verdict counts per case and engine (theory, cross-engine and curve checks; the "
             "worst verdict first).", ""]
    rows = []
    for case in cases:
        row = [case]
        for eng in engines:
            cnt = cells.get((case, eng))
            row.append("—" if cnt is None else
                       f"**{worst(cnt)}** ({counts_text(cnt)})")
        rows.append(row)
    lines += _md_table(["case"] + engines, rows)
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
        checks = [c for c in summary["checks"] if c["case"] == case]
        lines += ["### Checks", "", counts_text(verdict_counts(checks)) + ".", ""]
        lines += _md_table(["variant", "engine", "observable", "reference", "value",
                            "reference value", "rel. error", "tolerance", "verdict", "reason"],
                           [_check_cells(c)[1:] for c in checks])
    return "\n".join(lines) + "\n"


def _check_cells(c: Mapping[str, Any]) -> list[str]:
    return [c["case"], c["variant"], c["engine"], c["observable"], c["reference_kind"],
            fmt_num(c.get("value")), fmt_num(c.get("reference")), fmt_rel(c.get("rel_error")),
            fmt_tol(c), c["verdict"], c.get("reason") or ""]
