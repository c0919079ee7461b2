"""Cross-engine checks: every engine's scalar observable against every other engine's.

For each (case, variant) the runs of all engines are paired; for each ordered pair (engine A,
reference engine B) and each scalar observable one Check row is produced, shaped exactly like the
docs/contracts.md Check rows, with ``reference_kind = "engine:<B>"``::

    abs_error = |a - b|,   rel_error = |a - b| / |b|

The tolerance is the case's own: the theory check of the same (case, variant, engine A,
observable) carries ``tolerance`` and ``tolerance_kind`` and is reused; without one, any theory
check of that case and observable is used, and without any, :data:`DEFAULT_TOLERANCE`.
A check passes when the error (``rel`` or ``abs`` as the tolerance says) is at most the tolerance.

Verdicts other than ``pass``/``fail`` (each with its reason):

* A's run was not ``ok``: ``unsupported`` (A's run was unsupported) or ``error`` (it errored,
  timed out, was interrupted or went unstable unexpectedly); an *expected* blow-up is
  ``not-comparable``.
* B's run was not ``ok``: ``not-comparable`` ("reference engine B's run was unsupported: ...").
* The theory check of A or of B for this observable is ``not-comparable`` (e.g. YADE bonds do
  not break by bending moment, LAMMPS BPM uses an additive criterion, the theory does not fix
  which bond breaks): ``not-comparable`` with that reason carried over, never a silent pass/fail.
  Except a check whose ``reference_kind`` is ``theory:none`` (:data:`NO_THEORY_KIND`): the case
  has no closed form for that observable at all (a poured bed's height), which says nothing about
  whether two engines can be compared — its tolerance is the cross-engine tolerance and the
  engines are compared.
* A check whose ``reference_kind`` is ``theory:rule`` (:data:`RULE_KIND`): no closed form, and
  the value depends on the tangential rule a run used (an oblique impact whose contact point
  sticks). The two runs are compared when their native parameters name the same rule
  (own_solver.tangential.RULE_PARAMETERS: history, cap, frame, levers, friction limit), and are
  ``not-comparable`` otherwise, the reason naming each part in which the rules differ.
* A gave no finite value but B did: ``fail`` (the disagreement is booked once, on the engine that
  is missing the value); B gave no finite value: ``not-comparable``.

Everything here is a pure function of the summary dictionaries (no files, no engines).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

from own_solver.tangential import RULE_PARAMETERS

from .checks import CHECK_FIELDS, Check, Reference, Tolerance, compare

#: Used only when neither the variant nor the case has a theory tolerance for the observable.
DEFAULT_TOLERANCE = {"tolerance": 0.01, "tolerance_kind": "rel"}
#: The reference kind of an observable without any closed-form reference (compared between
#: engines only): it carries the tolerance but never makes the engine comparison not-comparable.
NO_THEORY_KIND = "theory:none"
#: The reference kind of an observable without a closed form that depends on the tangential rule
#: a run used: compared between runs of the same rule only (:func:`rule_difference`).
RULE_KIND = "theory:rule"
THEORY_KINDS = ("theory", NO_THEORY_KIND, RULE_KIND)

ENGINE_PREFIX = "engine:"
#: the reference_kind of a check against a published curve (comparisons.published)
PUBLISHED_PREFIX = "published:"


def check_row(**fields: Any) -> dict[str, Any]:
    """A Check row with exactly the DESIGN fields (missing ones None), built through
    :class:`comparisons.checks.Check` so that its validation (known verdict, a reason for every
    verdict but ``pass``) and its strict-JSON form apply here too."""
    unknown = set(fields) - set(CHECK_FIELDS)
    if unknown:
        raise ValueError(f"not Check fields: {sorted(unknown)}")
    row = {name: fields.get(name) for name in CHECK_FIELDS}
    row["reason"] = row["reason"] or ""
    return Check(**row).to_dict()


def is_cross_engine(check: Mapping[str, Any]) -> bool:
    return str(check.get("reference_kind") or "").startswith(ENGINE_PREFIX)


def is_published(check: Mapping[str, Any]) -> bool:
    """A check of a figure's runs against a published curve (comparisons.published)."""
    return str(check.get("reference_kind") or "").startswith(PUBLISHED_PREFIX)


def rule_difference(run_a: Mapping[str, Any], run_b: Mapping[str, Any]) -> str:
    """"" when the two runs' native parameters name the same tangential rule
    (own_solver.tangential.RULE_PARAMETERS), else what differs ("… run different tangential
    rules: cap together vs spring, …"), or which run does not name its rule."""
    natives = [run.get("native_parameters") or {} for run in (run_a, run_b)]
    silent = [run["engine"] for run, native in zip((run_a, run_b), natives, strict=True)
              if any(key not in native for key in RULE_PARAMETERS)]
    if silent:
        return (f"{silent[0]} does not name its tangential rule" if len(silent) == 1 else
                f"{' and '.join(silent)} do not name their tangential rules")
    a, b = natives
    parts = [f"{key.removeprefix('tangential_').replace('_', ' ')} {a[key]} vs {b[key]}"
             for key in RULE_PARAMETERS if a[key] != b[key]]
    if not parts:
        return ""
    return (f"{run_a['engine']} and {run_b['engine']} run different tangential rules: "
            + ", ".join(parts))


def finite_number(value: Any) -> float | None:
    """``value`` as a float when it is a finite real number (not a bool), else None."""
    if isinstance(value, bool) or value is None:
        return None
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def compare_values(value: float, reference: float, tolerance: float,
                   tolerance_kind: str) -> tuple[float, float | None, str, str]:
    """(abs_error, rel_error, verdict, reason) of two finite numbers under a tolerance, by the
    same rule as the theory checks (:func:`comparisons.checks.compare`): ``rel`` passes when
    |a − b| / |b| ≤ tolerance (a zero reference: only a == b), ``abs`` when |a − b| ≤ tolerance.
    """
    abs_error, rel_error, verdict, reason = compare(
        value, Reference(reference, kind="engine"), Tolerance(tolerance, tolerance_kind))
    if verdict == "fail":
        reason = f"{value:.6g} vs {reference:.6g}: {reason}"
    return abs_error, (rel_error if math.isfinite(rel_error) else None), verdict, reason


# --- indexing the summary -----------------------------------------------------------------
def _theory_index(checks: Iterable[Mapping[str, Any]]) -> dict[tuple, Mapping[str, Any]]:
    return {(c["case"], c["variant"], c["engine"], c["observable"]): c for c in checks
            if c.get("reference_kind") in THEORY_KINDS}


def _case_tolerances(checks: Iterable[Mapping[str, Any]]) -> dict[tuple, dict[str, Any]]:
    """(case, observable) -> the first theory tolerance found for it in any variant/engine."""
    out: dict[tuple, dict[str, Any]] = {}
    for c in checks:
        if c.get("reference_kind") not in THEORY_KINDS or finite_number(c.get("tolerance")) is None:
            continue
        out.setdefault((c["case"], c["observable"]),
                       {"tolerance": float(c["tolerance"]),
                        "tolerance_kind": c.get("tolerance_kind") or "rel"})
    return out


def group_runs(runs: Iterable[Mapping[str, Any]]) -> dict[tuple[str, str], list[Mapping]]:
    """(case, variant) -> its runs, in the order of the summary."""
    groups: dict[tuple[str, str], list[Mapping]] = {}
    for run in runs:
        groups.setdefault((run["case"], run["variant"]), []).append(run)
    return groups


def scalar_observables(group: Iterable[Mapping[str, Any]],
                       theory: Mapping[tuple, Mapping[str, Any]]) -> list[str]:
    """Observable names of a (case, variant) that are numbers (or null) in some run or are
    theory-checked, in first-seen order. Non-numeric entries (tables, strings) are left out."""
    names: list[str] = []
    group = list(group)
    for run in group:
        for name, value in (run.get("observables") or {}).items():
            if (value is None or finite_number(value) is not None
                    or isinstance(value, float)) and name not in names:
                names.append(name)
    keys = {(r["case"], r["variant"], r["engine"]) for r in group}
    for (case, variant, engine, obs), c in theory.items():
        if (case, variant, engine) in keys and obs not in names and obs != "stability" and (
                c.get("value") is None or finite_number(c.get("value")) is not None):
            names.append(obs)
    return names


def _not_ok(run: Mapping[str, Any]) -> tuple[str, str] | None:
    """(verdict, reason) for a run whose observables cannot be used, else None."""
    status = run.get("status")
    if status == "ok":
        return None
    why = f"{run['engine']} run {status}" + (f": {run.get('reason')}" if run.get("reason")
                                              else "")
    if status == "unsupported":
        return "unsupported", why
    if status == "unstable" and run.get("status_expected"):
        return "not-comparable", f"{why} (the variant expects the blow-up)"
    return "error", why


# --- the checks ---------------------------------------------------------------------------
def cross_engine_checks(summary: Mapping[str, Any], *,
                        default_tolerance: Mapping[str, Any] = DEFAULT_TOLERANCE
                        ) -> list[dict[str, Any]]:
    """One Check row per (case, variant, engine, observable, reference engine)."""
    checks = [c for c in summary.get("checks", []) if not is_cross_engine(c)]
    theory = _theory_index(checks)
    case_tol = _case_tolerances(checks)
    rows: list[dict[str, Any]] = []
    for (case, variant), group in group_runs(summary.get("runs", [])).items():
        if len(group) < 2:
            continue
        observables = scalar_observables(group, theory)
        for run_a in group:
            for run_b in group:
                if run_b is run_a or run_b["engine"] == run_a["engine"]:
                    continue
                for obs in observables:
                    rows.append(_pair_check(case, variant, run_a, run_b, obs, theory,
                                            case_tol, default_tolerance))
    return rows


def _pair_check(case: str, variant: str, run_a: Mapping, run_b: Mapping, obs: str,
                theory: Mapping[tuple, Mapping], case_tol: Mapping[tuple, dict],
                default_tolerance: Mapping[str, Any]) -> dict[str, Any]:
    a_name, b_name = run_a["engine"], run_b["engine"]
    th_a = theory.get((case, variant, a_name, obs))
    th_b = theory.get((case, variant, b_name, obs))
    tol = None
    for source in (th_a, th_b):
        if source is not None and finite_number(source.get("tolerance")) is not None:
            tol = {"tolerance": float(source["tolerance"]),
                   "tolerance_kind": source.get("tolerance_kind") or "rel"}
            break
    tol = tol or case_tol.get((case, obs)) or dict(default_tolerance)
    a = finite_number((run_a.get("observables") or {}).get(obs))
    b = finite_number((run_b.get("observables") or {}).get(obs))
    row = dict(case=case, variant=variant, engine=a_name, observable=obs, value=a, reference=b,
               reference_kind=f"{ENGINE_PREFIX}{b_name}", **tol)

    bad_a, bad_b = _not_ok(run_a), _not_ok(run_b)
    if bad_a is not None:
        return check_row(**row, verdict=bad_a[0], reason=bad_a[1])
    if bad_b is not None:
        return check_row(**row, verdict="not-comparable",
                         reason=f"reference engine {bad_b[1]}")
    for name, th in ((a_name, th_a), (b_name, th_b)):
        if th is None:
            continue
        if th.get("reference_kind") == RULE_KIND:
            differs = rule_difference(run_a, run_b)
            if differs:
                return check_row(**row, verdict="not-comparable",
                                 reason=f"{name}: {th.get('reason') or 'no closed form'}; "
                                        f"{differs}")
        elif th.get("verdict") == "not-comparable" and th.get("reference_kind") != NO_THEORY_KIND:
            return check_row(**row, verdict="not-comparable",
                             reason=f"{name}: {th.get('reason') or 'not comparable with theory'}")
    if a is None and b is None:
        return check_row(**row, verdict="not-comparable",
                         reason=f"neither {a_name} nor {b_name} gave a finite value")
    if b is None:
        return check_row(**row, verdict="not-comparable",
                         reason=f"reference engine {b_name} gave no finite value")
    if a is None:
        return check_row(**row, verdict="fail",
                         reason=f"{a_name} gave no finite value; {b_name} gave {b:.6g}")
    abs_error, rel_error, verdict, reason = compare_values(
        a, b, tol["tolerance"], tol["tolerance_kind"])
    if reason:
        reason = f"{a_name} vs {b_name}: {reason}"
    return check_row(**row, abs_error=abs_error, rel_error=rel_error, verdict=verdict,
                     reason=reason)
