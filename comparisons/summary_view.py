"""How a summary is read for the reports: its cases, engines, verdict counts, and numbers and
checks as text (shared by the Markdown, JUnit and HTML writers)."""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from .curves import resolve_run_dir
from .pairwise import is_cross_engine

VERDICTS = ("pass", "fail", "error", "not-comparable", "unsupported")
#: Severity for colouring a cell by its worst verdict.
SEVERITY = {"pass": 0, "unsupported": 1, "not-comparable": 2, "fail": 3, "error": 4}


def fmt_num(x: Any, digits: int = 6) -> str:
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, float):
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return f"{x:.{digits}g}"
    return str(x)


def fmt_rel(x: Any) -> str:
    return "—" if x is None else f"{float(x):.3%}".replace("%", " %")


def fmt_tol(check: Mapping[str, Any]) -> str:
    tol = check.get("tolerance")
    if tol is None:
        return "—"
    return fmt_rel(tol) if check.get("tolerance_kind") == "rel" else f"±{fmt_num(tol, 3)}"


def ordered(values: Iterable[str]) -> list[str]:
    return list(dict.fromkeys(values))


def cases_of(summary: Mapping[str, Any]) -> list[str]:
    return ordered([r["case"] for r in summary["runs"]] + [c["case"] for c in summary["checks"]])


def engines_of(summary: Mapping[str, Any]) -> list[str]:
    return ordered([r["engine"] for r in summary["runs"]] +
                   [c["engine"] for c in summary["checks"]])


def verdict_counts(checks: Iterable[Mapping[str, Any]]) -> dict[str, int]:
    counts = {v: 0 for v in VERDICTS}
    for c in checks:
        counts[c["verdict"]] = counts.get(c["verdict"], 0) + 1
    return counts


def worst(counts: Mapping[str, int]) -> str | None:
    present = [v for v, n in counts.items() if n]
    return max(present, key=lambda v: SEVERITY.get(v, 5)) if present else None


def matrix(summary: Mapping[str, Any]) -> dict[tuple[str, str], dict[str, int]]:
    """(case, engine) -> verdict counts over all its checks (every variant and reference)."""
    out: dict[tuple[str, str], dict[str, int]] = {}
    for c in summary["checks"]:
        cell = out.setdefault((c["case"], c["engine"]), {v: 0 for v in VERDICTS})
        cell[c["verdict"]] = cell.get(c["verdict"], 0) + 1
    return out


def check_family(check: Mapping[str, Any]) -> str:
    if str(check["observable"]).startswith("curve:"):
        return "curve"
    return "engine" if is_cross_engine(check) else "theory"


def counts_text(counts: Mapping[str, int]) -> str:
    return ", ".join(f"{n} {v}" for v, n in counts.items() if n) or "no checks"


def run_link(run: Mapping[str, Any], out_dir: Path) -> str | None:
    """The run directory relative to the report, or None."""
    d = resolve_run_dir(run, out_dir)
    if d is None:
        return None
    return Path(os.path.relpath(d.resolve(), Path(out_dir).resolve())).as_posix() + "/"


def check_message(c: Mapping[str, Any]) -> str:
    """The numbers of a check in one line (used by junit and the HTML titles)."""
    parts = [f"{c['observable']} = {fmt_num(c.get('value'))}",
             f"{c['reference_kind']} {fmt_num(c.get('reference'))}"]
    if c.get("abs_error") is not None:
        parts.append(f"abs error {fmt_num(c['abs_error'], 4)}")
    if c.get("rel_error") is not None:
        parts.append(f"rel error {fmt_rel(c['rel_error'])}")
    parts.append(f"tolerance {fmt_tol(c)} ({c.get('tolerance_kind')})")
    text = ", ".join(parts)
    return f"{text}: {c['reason']}" if c.get("reason") else text
