"""The cases' declarations for a suite's results (summary.json ``cases``): each case's notes,
the focus and theory curves of each variant that ran, and the theory curves across each sweep
(comparisons.declarations is the format; the cases' modules hold the content)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from comparisons.declarations import CaseDeclaration, PitfallDeclaration, find_sweeps
from own_solver import strict_json

from .cases import get_case
from .errors import InputError


def _number(value: Any) -> float | None:
    if isinstance(value, bool):
        return None
    try:
        return float(value)
    except (TypeError, ValueError):
        return None


def declare(case_name: str, runs: Sequence[Mapping[str, Any]],
            scenarios: Mapping[tuple[str, str], Any] | None = None) -> CaseDeclaration:
    """The declaration of one case for its runs (each variant once; ``scenarios`` (case,
    variant) -> Scenario already built, so planning is not repeated)."""
    case = get_case(case_name)
    variants = []
    seen: set[str] = set()
    for run in runs:
        if run["variant"] in seen:
            continue
        seen.add(run["variant"])
        params = strict_json.decode(run.get("params") or {})
        try:
            variants.append(case.declare_variant(
                params, run["variant"], (scenarios or {}).get((case_name, run["variant"]))))
        except (InputError, ArithmeticError, ValueError):
            continue  # parameters this version of the case no longer plans: nothing to draw
    sweeps = []
    for sweep in find_sweeps(runs):
        members = [r for r in runs if r["variant"] in sweep["variants"]]
        values = strict_json.decode(
            list(dict.fromkeys(r["params"].get(sweep["param"]) for r in members)))
        try:
            sweeps += case.sweep_curves(sweep["param"], strict_json.decode(sweep["fixed"]),
                                        values)
        except (InputError, ArithmeticError, ValueError):
            continue
    try:
        figures = tuple(case.paper_figures([r for r in runs if r.get("status") == "ok"]))
    except (InputError, ArithmeticError, ValueError, KeyError, TypeError):
        figures = ()  # rows of another version of the case: nothing to draw
    ran = {r["variant"] for r in runs}
    pitfalls = []
    for pitfall in case.pitfalls:
        faithful, naive = (case.variant(case.resolve(v)) for v in case.pitfall_variants(pitfall))
        if faithful in ran and naive in ran:
            pitfalls.append(PitfallDeclaration(pitfall.name, pitfall.title, faithful, naive,
                                               pitfall.observables, pitfall.reason))
    return CaseDeclaration(case.name, case.description, case.notes, tuple(variants),
                           tuple(sweeps), figures, tuple(pitfalls))


def declarations(runs: Sequence[Mapping[str, Any]],
                 scenarios: Mapping[tuple[str, str], Any] | None = None) -> list[dict[str, Any]]:
    """summary.json ``cases``: one declaration per case of ``runs``, in their order."""
    out = []
    for name in dict.fromkeys(r["case"] for r in runs):
        try:
            out.append(declare(name, [r for r in runs if r["case"] == name],
                               scenarios).to_dict())
        except InputError:  # a case this version no longer has
            continue
    return strict_json.encode(out)
