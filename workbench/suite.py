"""The default suite: every case's default variant, its teaching variants and the teaching
sweeps, in the order a reader meets them in the report."""

from __future__ import annotations

from typing import Any

from .cases import all_cases


def default_suite() -> list[tuple[str, list[dict[str, Any]]]]:
    """(case name, list of parameter overrides), one entry per case; ``{}`` is the default."""
    return [(case.name, [{}] + [dict(v) for v in case.teaching_variants])
            for case in all_cases()]
