"""The default suite: every case's default variant, its teaching variants and its teaching
sweeps (each case declares them: ``Case.teaching_variants``, ``Case.teaching_sweeps``), in the
order a reader meets them in the report.
"""

from __future__ import annotations

from typing import Any

from .cases import all_cases


def default_suite() -> list[tuple[str, list[dict[str, Any]]]]:
    """(case name, list of parameter overrides), one entry per case; ``{}`` is the default.
    A sweep point equal to a variant already listed is not run twice."""
    suite = []
    for case in all_cases():
        variants: list[dict[str, Any]] = []
        seen: set[str] = set()
        for overrides in [{}, *case.teaching_variants, *case.teaching_sweeps()]:
            label = case.variant(case.resolve(overrides))
            if label not in seen:
                seen.add(label)
                variants.append(dict(overrides))
        suite.append((case.name, variants))
    return suite
