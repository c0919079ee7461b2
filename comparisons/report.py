"""Reports of a results directory: ``report.html``, ``report.md``, ``summary.json``, ``junit.xml``.

:func:`write_reports` is what ``workbench report DIR`` and ``workbench run`` call. It first
completes the summary with the cross-engine checks (:mod:`comparisons.pairwise`), the curve
agreement checks (:mod:`comparisons.curves`) and the checks against published curves
(:mod:`comparisons.published`) — rows already in the summary with an ``engine:<name>`` or a
``published:<source>`` reference are recomputed, never duplicated — then writes each format:

* ``summary.json`` — the docs/contracts.md schema, strict RFC 8259: a non-finite number is
``null``, an
  infinite parameter (under ``params`` or ``native_parameters``) is the string ``"inf"``;
* ``report.md`` — the accuracy table, the pitfalls table (when the summary declares
  pitfalls), the two summary matrices, the failures, and per case its check tables and native
  parameters;
* ``junit.xml`` — one ``<testsuite>`` per case, one ``<testcase>`` per check (classname
  ``case/engine``, name ``variant: observable vs reference_kind``, time its share of the run's
  wall time): ``fail`` → ``<failure>``, ``error`` → ``<error>``,
  ``unsupported``/``not-comparable`` → ``<skipped>`` with the reason;
* ``report.html`` — one self-contained page (:mod:`comparisons.report_html`).
"""

from __future__ import annotations

import copy
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from own_solver import strict_json

from .curves import curve_checks, resolve_run_dir
from .files import atomic_write_text
from .pairwise import cross_engine_checks, is_cross_engine, is_published
from .published import figure_checks
from .report_html import html_report
from .report_junit import junit_xml
from .report_md import markdown

FORMATS = ("html", "md", "json", "junit")
FILES = {"html": "report.html", "md": "report.md", "json": "summary.json", "junit": "junit.xml"}
_PARAMETER_KEYS = ("params", "native_parameters")


# --- the complete summary -------------------------------------------------------------------
def relocated(summary: Mapping[str, Any], results_dir: Path, out_dir: Path) -> dict[str, Any]:
    """The summary of ``results_dir`` for reports written into ``out_dir``: the same, or, in
    another folder, a copy whose runs record their directories as absolute paths, so that the
    report's run links and a later report of ``out_dir`` still find them."""
    if Path(out_dir).resolve() == Path(results_dir).resolve():
        return dict(summary)
    runs = []
    for run in summary["runs"]:
        found = resolve_run_dir(run, results_dir)
        runs.append(dict(run) if found is None else {**run, "run_dir": str(found.resolve())})
    return {**summary, "runs": runs}


def complete_summary(out_dir: Path | None, summary: Mapping[str, Any]) -> dict[str, Any]:
    """The summary with cross-engine, curve and published-curve checks added (a new dict;
    input untouched; rows of an earlier completion are recomputed, not kept)."""
    full = copy.deepcopy(dict(summary))
    own = [c for c in full.get("checks", []) if not is_cross_engine(c) and not is_published(c)]
    full["checks"] = own
    full["checks"] = (own + cross_engine_checks(full) + curve_checks(full, out_dir)
                      + figure_checks(full))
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
            text = html_report(full, out_dir)
        atomic_write_text(path, text)
        written[fmt] = path
    return written["html"] if "html" in written else written[formats[0]]
