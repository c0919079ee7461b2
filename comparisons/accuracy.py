"""Who is right, and by how much: the accuracy table of the reports' first section, and the
agreement between engines per (case, variant, observable) that the case sections list.

:func:`accuracy_rows` gives one row per (case, observable): for each engine its error against
theory — the worst error over the variants (naming the variant) and the default variant's —
and the spread between the engines, the largest difference of any pair (naming the variant and
the pair). The error is the one the check's tolerance is about (:func:`error_of`): |rel_error|
for a ``rel`` tolerance, ``abs_error`` for an ``abs`` one — an observable judged absolutely has
references at or near zero (a rebound spin, a bond index), where a relative error says nothing.
Only checks that judged a value (``pass`` or ``fail``) with a numeric error count: a
``not-comparable`` check's number is against a reference that does not apply (outside its
validity, another model), an ``unsupported`` one has none. The theory columns come from the
theory checks, the spread from the scalar cross-engine checks (:mod:`comparisons.pairwise`).
Pitfall demonstrations (``translation`` = ``naive``) are left out: they are wrong on purpose.

Each error is graded against the tolerance of its own check (:func:`grade`): ``good`` below
:data:`GOOD_FRACTION` of it, ``within`` up to it, ``beyond`` above it.

Pure functions of the summary dictionaries; the Markdown and HTML writers only format.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from .pairwise import finite_number
from .summary_view import (
    VERDICTS,
    cases_of,
    cell_verdict,
    check_family,
    engines_of,
    judged_checks,
    ordered,
    pair_groups,
    pair_verdict,
)

#: An error below this fraction of its tolerance is graded ``good`` (well inside it).
GOOD_FRACTION = 0.1
GRADES = ("good", "within", "beyond", "none")
#: The verdicts whose errors count: the check judged the value against an applicable reference.
JUDGED = ("pass", "fail")
DEFAULT_VARIANT = "default"


def error_of(check: Mapping[str, Any]) -> float | None:
    """The error a check's tolerance is about: |rel_error| (``rel``) or ``abs_error``
    (``abs``); None when it is not a finite number."""
    kind = check.get("tolerance_kind") or "rel"
    error = finite_number(check.get("rel_error" if kind == "rel" else "abs_error"))
    return None if error is None else abs(error)


def grade(check: Mapping[str, Any]) -> str:
    """``good``, ``within``, ``beyond`` the check's tolerance, or ``none`` without a tolerance
    or an error of its kind."""
    tolerance = finite_number(check.get("tolerance"))
    error = error_of(check)
    if tolerance is None or error is None:
        return "none"
    if error <= GOOD_FRACTION * tolerance:
        return "good"
    return "within" if error <= tolerance else "beyond"


@dataclass(frozen=True)
class Error:
    """One error (:func:`error_of`; ``tolerance_kind`` says which) and where it is: its variant,
    its check's tolerance and grade, and for a spread between engines the pair that differs
    most."""

    value: float
    variant: str
    grade: str
    tolerance: float | None
    tolerance_kind: str
    pair: tuple[str, ...] = ()


def _error(check: Mapping[str, Any], pair: tuple[str, ...] = ()) -> Error:
    return Error(error_of(check), check["variant"], grade(check),  # type: ignore[arg-type]
                 finite_number(check.get("tolerance")), check.get("tolerance_kind") or "rel",
                 pair)


def _has_error(check: Mapping[str, Any]) -> bool:
    return check["verdict"] in JUDGED and error_of(check) is not None


def _largest(errors: Iterable[Error]) -> Error | None:
    return max(errors, key=lambda e: e.value, default=None)


@dataclass(frozen=True)
class EngineAccuracy:
    """One engine on one (case, observable): the worst error over the ``variants`` it has a
    numeric error for, the default variant's, and when it has none, why (``note``)."""

    engine: str
    worst: Error | None
    default: Error | None
    variants: int
    note: str = ""


@dataclass(frozen=True)
class AccuracyRow:
    case: str
    observable: str
    engines: tuple[EngineAccuracy, ...]
    #: Variants with a numeric theory error on any engine.
    variants: int
    spread: Error | None
    spread_default: Error | None
    spread_variants: int
    #: The tolerance of the row's checks (a case has one per observable).
    tolerance: float | None = None
    tolerance_kind: str = "rel"


def worse_than_default(default: Error | None, worst: Error | None) -> Error | None:
    """``worst`` where another variant is worse than the default one (or there is no default
    error), else None: the table names a worst variant only when it adds something."""
    if worst is None or (default is not None and worst.value <= default.value):
        return None
    return worst


def _note(checks: Sequence[Mapping[str, Any]]) -> str:
    """Why an engine has no numeric error on an observable: its checks' verdicts."""
    verdicts = ordered(c["verdict"] for c in checks)
    if not verdicts:
        return ""
    if verdicts == ["unsupported"]:
        return "unsupported"
    judged = [v for v in verdicts if v != "unsupported"]
    return "not comparable" if judged == ["not-comparable"] else "no numeric error"


def accuracy_rows(summary: Mapping[str, Any]) -> list[AccuracyRow]:
    """One :class:`AccuracyRow` per (case, observable) that has a numeric error against theory
    or between engines, in the order of the summary; engines in the summary's order."""
    engines = engines_of(summary)
    checks = judged_checks(summary)
    theory: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for c in checks:
        if check_family(c) == "theory":
            theory.setdefault((c["case"], c["observable"]), []).append(c)
    spreads: dict[tuple[str, str], list[Error]] = {}
    for (case, _, obs, pair), rows in pair_groups(checks, engines).items():
        for c in rows:
            if check_family(c) == "engine" and _has_error(c):
                spreads.setdefault((case, obs), []).append(_error(c, pair))
    case_rank = {case: k for k, case in enumerate(cases_of(summary))}
    keys = sorted(ordered([(c["case"], c["observable"]) for c in checks
                           if check_family(c) in ("theory", "engine")]),
                  key=lambda key: case_rank[key[0]])
    out = []
    for key in keys:
        rows = theory.get(key, [])
        spread = spreads.get(key, [])
        numeric = [c for c in rows if _has_error(c)]
        if not numeric and not spread:
            continue
        per_engine = []
        for eng in engines:
            mine = [c for c in rows if c["engine"] == eng]
            errors = [_error(c) for c in mine if _has_error(c)]
            per_engine.append(EngineAccuracy(
                eng, _largest(errors),
                _largest(e for e in errors if e.variant == DEFAULT_VARIANT),
                len({e.variant for e in errors}), "" if errors else _note(mine)))
        some = next((e for a in per_engine for e in (a.worst, a.default) if e),
                    _largest(spread))
        out.append(AccuracyRow(
            key[0], key[1], tuple(per_engine), len({c["variant"] for c in numeric}),
            _largest(spread), _largest(e for e in spread if e.variant == DEFAULT_VARIANT),
            len({e.variant for e in spread}), some.tolerance if some else None,
            some.tolerance_kind if some else "rel"))
    return out


# --- the agreement between engines, per variant --------------------------------------------
@dataclass(frozen=True)
class Agreement:
    """The engines on one (case, variant, observable): each engine's value, the spread (the
    largest error of any pair (:func:`error_of`), and that pair), the pairs' verdicts, each pair
    once, the row's verdict (:func:`comparisons.summary_view.cell_verdict` of those) and the
    reason of the pair that decides it."""

    case: str
    variant: str
    observable: str
    values: tuple[tuple[str, float | None], ...]
    spread: Error | None
    counts: Mapping[str, int]
    verdict: str
    reason: str
    tolerance: float | None
    tolerance_kind: str


def agreement_rows(checks: Sequence[Mapping[str, Any]], engines: Sequence[str]
                   ) -> list[Agreement]:
    """One :class:`Agreement` per (case, variant, observable) of the cross-engine checks in
    ``checks`` (scalar and curve), in their order. A curve's value is its peak |value|."""
    by_obs: dict[tuple[str, str, str], list[tuple[tuple[str, str],
                                                  list[Mapping[str, Any]]]]] = {}
    for (case, variant, obs, pair), rows in pair_groups(checks, engines).items():
        by_obs.setdefault((case, variant, obs), []).append((pair, rows))
    out = []
    for (case, variant, obs), pairs in by_obs.items():
        values: dict[str, float | None] = {}
        for _, rows in pairs:
            for c in rows:
                if values.get(c["engine"]) is None:
                    values[c["engine"]] = finite_number(c.get("value"))
        counts = {v: 0 for v in VERDICTS}
        verdicts = []
        for pair, rows in pairs:
            verdict = pair_verdict(rows)
            counts[verdict] += 1
            verdicts.append((verdict, pair, rows))
        verdict = cell_verdict(counts) or "not-comparable"
        deciding = next(rows for v, _, rows in verdicts if v == verdict)
        reason = next((c.get("reason") for c in deciding
                       if c["verdict"] == verdict and c.get("reason")), "")
        spread = _largest(_error(c, pair) for _, pair, rows in verdicts for c in rows
                          if _has_error(c))
        tol = next((c for _, _, rows in verdicts for c in rows
                    if finite_number(c.get("tolerance")) is not None), {})
        out.append(Agreement(case, variant, obs,
                             tuple((e, values.get(e)) for e in engines if e in values),
                             spread, counts, verdict, reason or "",
                             finite_number(tol.get("tolerance")),
                             tol.get("tolerance_kind") or "rel"))
    return out
