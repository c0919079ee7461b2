"""``junit.xml``: one ``<testcase>`` per check (classname ``case.variant.engine``, name
``observable vs reference_kind``)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping
from typing import Any

from .summary_view import VERDICTS, cases_of, check_message, verdict_counts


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
