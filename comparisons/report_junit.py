"""``junit.xml``: one ``<testsuite>`` per case, one ``<testcase>`` per check.

A CI viewer splits a classname at its dots into packages, and variant names carry dots in their
values (``restitution=0.3``), so the classname is ``case/engine`` (dots in either replaced by
``_``) and the variant goes into the test name: ``variant: observable vs reference_kind``. The
pair (classname, name) is unique, as (case, variant, engine, observable, reference_kind) is.

Times are the runs' wall times: a check of (case, variant, engine) — theory, cross-engine (keyed
by the engine whose value is checked) or curve row — gets that run's ``wall_s`` divided by the
number of checks of the run, so the testcases of a run add up to its wall time, a testsuite's
time is the sum of its testcases and the root's the sum of the suites. A check without a run
(or a run without ``wall_s``) takes 0 s; a run without checks has no testcase.

``fail`` is a ``<failure>``, ``error`` an ``<error>``, ``unsupported`` and ``not-comparable``
are ``<skipped>`` with the reason.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from typing import Any

from .pairwise import finite_number
from .summary_view import VERDICTS, cases_of, check_message, verdict_counts


def classname(check: Mapping[str, Any]) -> str:
    """``case/engine``: no dot, so a CI viewer does not split it into packages."""
    return f"{check['case']}/{check['engine']}".replace(".", "_")


def testcase_name(check: Mapping[str, Any]) -> str:
    """``variant: observable vs reference_kind`` (unique within its classname)."""
    return f"{check['variant']}: {check['observable']} vs {check['reference_kind']}"


def check_times_s(summary: Mapping[str, Any]) -> list[float]:
    """Each check's share of its run's wall time, in the order of ``summary["checks"]``."""
    checks: Sequence[Mapping[str, Any]] = summary["checks"]
    wall: dict[tuple, float] = {}
    for r in summary.get("runs", []):
        wall.setdefault((r["case"], r["variant"], r["engine"]),
                        finite_number(r.get("wall_s")) or 0.0)
    keys = [(c["case"], c["variant"], c["engine"]) for c in checks]
    n_checks: dict[tuple, int] = {}
    for key in keys:
        n_checks[key] = n_checks.get(key, 0) + 1
    return [wall.get(key, 0.0) / n_checks[key] for key in keys]


def _seconds(t: float) -> str:
    """JUnit's time: a plain decimal number of seconds (no exponent)."""
    return f"{t:.6f}"


def junit_xml(summary: Mapping[str, Any]) -> str:
    """JUnit XML: <testsuites> of one <testsuite> per case, one <testcase> per check."""
    checks = summary["checks"]
    times = check_times_s(summary)
    root = ET.Element("testsuites", name="workbench")
    totals = {"tests": 0, "failures": 0, "errors": 0, "skipped": 0}
    total_s = 0.0
    for case in cases_of(summary):
        timed = [(c, t) for c, t in zip(checks, times, strict=True) if c["case"] == case]
        case_checks = [c for c, _ in timed]
        if not case_checks:
            continue
        counts = verdict_counts(case_checks)
        unknown = sum(n for v, n in counts.items() if v not in VERDICTS)
        attrs = {"tests": len(case_checks), "failures": counts["fail"],
                 "errors": counts["error"] + unknown,
                 "skipped": counts["unsupported"] + counts["not-comparable"]}
        suite_s = sum(t for _, t in timed)
        total_s += suite_s
        suite = ET.SubElement(root, "testsuite", name=case, time=_seconds(suite_s),
                              **{k: str(v) for k, v in attrs.items()})
        for k, v in attrs.items():
            totals[k] += v
        for c, t in timed:
            tc = ET.SubElement(suite, "testcase", classname=classname(c), name=testcase_name(c),
                               time=_seconds(t))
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
    root.set("time", _seconds(total_s))
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") \
        + "\n"
