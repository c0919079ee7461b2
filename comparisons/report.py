"""Reports of a results directory: ``report.html``, ``report.md``, ``summary.json``, ``junit.xml``.

:func:`write_reports` is what ``workbench report DIR`` and ``workbench run`` call. It first
completes the summary with the cross-engine checks (:mod:`comparisons.pairwise`) and the curve
agreement checks (:mod:`comparisons.curves`) — rows already in the summary with an
``engine:<name>`` reference are recomputed, never duplicated — then writes each format:

* ``summary.json`` — the DESIGN.md schema, strict RFC 8259: a non-finite number is ``null``, an
  infinite parameter (under ``params`` or ``native_parameters``) is the string ``"inf"``;
* ``report.md`` — summary matrix, and per case its check table and native parameters;
* ``junit.xml`` — one ``<testcase>`` per check (classname ``case.variant.engine``, name
  ``observable vs reference_kind``): ``fail`` → ``<failure>``, ``error`` → ``<error>``,
  ``unsupported``/``not-comparable`` → ``<skipped>`` with the reason;
* ``report.html`` — one self-contained page (:mod:`comparisons.report_html`).
"""

from __future__ import annotations

import copy
import json
import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from own_solver import strict_json

from .curves import curve_checks
from .files import atomic_write_text
from .pairwise import cross_engine_checks, is_cross_engine

FORMATS = ("html", "md", "json", "junit")
FILES = {"html": "report.html", "md": "report.md", "json": "summary.json", "junit": "junit.xml"}
VERDICTS = ("pass", "fail", "error", "not-comparable", "unsupported")
#: Severity for colouring a cell by its worst verdict.
SEVERITY = {"pass": 0, "unsupported": 1, "not-comparable": 2, "fail": 3, "error": 4}
_PARAMETER_KEYS = ("params", "native_parameters")


# --- the complete summary -------------------------------------------------------------------
def complete_summary(out_dir: Path | None, summary: Mapping[str, Any]) -> dict[str, Any]:
    """The summary with cross-engine and curve checks added (a new dict; input untouched)."""
    full = copy.deepcopy(dict(summary))
    own = [c for c in full.get("checks", []) if not is_cross_engine(c)]
    full["checks"] = own
    full["checks"] = own + cross_engine_checks(full) + curve_checks(full, out_dir)
    full.setdefault("schema_version", 1)
    full.setdefault("runs", [])
    return full


def strict(obj: Any) -> Any:
    """Strict-JSON values: NaN → null; ±inf → "inf"/"-inf" under parameters, else null."""
    return strict_json.encode(obj, infinity="null", string_infinity_under=_PARAMETER_KEYS)


def dumps_strict(summary: Mapping[str, Any]) -> str:
    return json.dumps(strict(summary), indent=1, allow_nan=False, ensure_ascii=False) + "\n"


def write_reports(out_dir: Path, summary: Mapping[str, Any],
                  formats: Sequence[str] = FORMATS) -> Path:
    """Write the requested formats into ``out_dir``; returns the main report's path
    (``report.html`` when written, else the first format asked for)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    formats = list(dict.fromkeys(formats or FORMATS))
    bad = [f for f in formats if f not in FORMATS]
    if bad:
        raise ValueError(f"unknown report format(s) {bad}; known: {list(FORMATS)}")
    full = complete_summary(out_dir, summary)
    written: dict[str, Path] = {}
    for fmt in formats:
        path = out_dir / FILES[fmt]
        if fmt == "json":
            text = dumps_strict(full)
        elif fmt == "md":
            text = markdown(full, out_dir)
        elif fmt == "junit":
            text = junit_xml(full)
        else:
            from .report_html import html_report

            text = html_report(full, out_dir)
        atomic_write_text(path, text)
        written[fmt] = path
    return written["html"] if "html" in written else written[formats[0]]


# --- shared helpers -------------------------------------------------------------------------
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
    from .curves import resolve_run_dir

    d = resolve_run_dir(run, out_dir)
    if d is None:
        return None
    return Path(os.path.relpath(d.resolve(), Path(out_dir).resolve())).as_posix() + "/"


# --- markdown -------------------------------------------------------------------------------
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


# --- junit ----------------------------------------------------------------------------------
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


def junit_xml(summary: Mapping[str, Any]) -> str:
    """JUnit XML: <testsuites> of one <testsuite> per case, one <testcase> per check."""
    checks = summary["checks"]
    root = ET.Element("testsuites", name="workbench")
    totals = {"tests": 0, "failures": 0, "errors": 0, "skipped": 0}
    for case in cases_of(summary):
        case_checks = [c for c in checks if c["case"] == case]
        if not case_checks:
            continue
        counts = verdict_counts(case_checks)
        unknown = sum(n for v, n in counts.items() if v not in VERDICTS)
        attrs = {"tests": len(case_checks), "failures": counts["fail"],
                 "errors": counts["error"] + unknown,
                 "skipped": counts["unsupported"] + counts["not-comparable"]}
        suite = ET.SubElement(root, "testsuite", name=case, time="0",
                              **{k: str(v) for k, v in attrs.items()})
        for k, v in attrs.items():
            totals[k] += v
        for c in case_checks:
            tc = ET.SubElement(suite, "testcase",
                               classname=f"{c['case']}.{c['variant']}.{c['engine']}",
                               name=f"{c['observable']} vs {c['reference_kind']}", time="0")
            msg = check_message(c)
            if c["verdict"] == "fail":
                ET.SubElement(tc, "failure", message=msg, type="fail").text = msg
            elif c["verdict"] == "error":
                ET.SubElement(tc, "error", message=msg, type="error").text = msg
            elif c["verdict"] in ("unsupported", "not-comparable"):
                ET.SubElement(tc, "skipped",
                              message=f"{c['verdict']}: {c.get('reason') or ''}")
            elif c["verdict"] != "pass":
                ET.SubElement(tc, "error", message=f"unknown verdict {c['verdict']!r}: {msg}",
                              type="unknown-verdict")
            ET.SubElement(tc, "system-out").text = msg
    for k, v in totals.items():
        root.set(k, str(v))
    root.set("time", "0")
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") \
        + "\n"
