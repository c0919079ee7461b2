"""Check rows: one observable of one run against one reference, with a verdict and its reason.

A :class:`Check` has exactly the docs/contracts.md fields. The verdict logic (:func:`compare`),
first
that applies:

* the reference is outside its range of validity (``Reference.valid`` false), or there is no
  finite reference value: ``not-comparable``, with the reference's reason;
* the value is NaN or infinite: ``fail`` — the run ran but did not show the observable (no
  contact, no bond broke); the reason says "not measured";
* ``tolerance_kind`` ``rel``: ``pass`` when |value − reference| / |reference| ≤ tolerance;
  ``abs``: ``pass`` when |value − reference| ≤ tolerance (used where the reference can be 0);
  otherwise ``fail`` with the error and the tolerance in the reason.

An observable that the case should have produced but is missing from the observables dict (the
extraction raised, the table was absent) is an ``error`` row (:func:`error_check`); an engine
that cannot express the scenario gives ``unsupported`` rows (:func:`unsupported_checks`). Every
verdict other than ``pass`` carries a reason.

Kept free of workbench imports so that comparisons/ stays engine-agnostic.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from typing import Any, Literal

VERDICTS = ("pass", "fail", "not-comparable", "unsupported", "error")
CHECK_FIELDS = ("case", "variant", "engine", "observable", "value", "reference",
                "reference_kind", "abs_error", "rel_error", "tolerance", "tolerance_kind",
                "verdict", "reason")


@dataclass(frozen=True)
class Tolerance:
    """How close a value must be to its reference: ``rel`` (fraction of |reference|) or ``abs``
    (in the observable's unit; for references that can be zero)."""

    value: float
    kind: Literal["rel", "abs"] = "rel"

    def __post_init__(self) -> None:
        if self.kind not in ("rel", "abs"):
            raise ValueError(f"tolerance kind must be 'rel' or 'abs', got {self.kind!r}")
        if not (float(self.value) >= 0.0) or math.isinf(float(self.value)):
            raise ValueError(f"tolerance must be a finite number >= 0, got {self.value!r}")


@dataclass(frozen=True)
class Reference:
    """A reference value: ``kind`` is ``theory`` (or ``theory:<name>`` for a second, named
    closed form such as ``theory:euler-bernoulli``); ``valid`` false means the case's
    parameters are outside the formula's range of validity, and ``reason`` says why.

    ``informative``: a reference a correct solver need not meet (a continuum limit the discrete
    model only approaches, an empirical range): it is compared and shown, but a value outside
    its tolerance is ``not-comparable`` with the numbers and ``reason`` — never a ``fail``."""

    value: float
    kind: str = "theory"
    valid: bool = True
    reason: str = ""
    informative: bool = False


@dataclass(frozen=True)
class Check:
    case: str
    variant: str
    engine: str
    observable: str
    value: float | None
    reference: float | None
    reference_kind: str
    abs_error: float | None
    rel_error: float | None
    tolerance: float | None
    tolerance_kind: str | None
    verdict: str
    reason: str = ""

    def __post_init__(self) -> None:
        if self.verdict not in VERDICTS:
            raise ValueError(f"verdict must be one of {VERDICTS}, got {self.verdict!r}")
        if self.verdict != "pass" and not self.reason:
            raise ValueError(f"a {self.verdict!r} check needs a reason")

    def to_dict(self) -> dict[str, Any]:
        """Strict-JSON dict (RFC 8259): non-finite numbers become None."""
        return {k: _finite_or_none(v) for k, v in asdict(self).items()}


def _finite_or_none(value: Any) -> Any:
    if isinstance(value, bool) or value is None:
        return value
    if isinstance(value, int | float):
        value = float(value)
        return value if math.isfinite(value) else None
    return value


def _is_finite(value: Any) -> bool:
    return value is not None and not isinstance(value, bool) and math.isfinite(float(value))


def errors(value: float, reference: float) -> tuple[float, float]:
    """(|value − reference|, |value − reference| / |reference|); NaN where undefined
    (the relative error of a zero reference is infinite unless the value is zero too)."""
    if not (_is_finite(value) and _is_finite(reference)):
        return math.nan, math.nan
    abs_error = abs(float(value) - float(reference))
    if reference == 0.0:
        rel_error = 0.0 if abs_error == 0.0 else math.inf
    else:
        rel_error = abs_error / abs(float(reference))
    return abs_error, rel_error


def relative_difference(value: float, reference: float) -> float:
    """(value − reference)/|reference| with its sign (``errors`` keeps the magnitude); against
    a zero reference 0 when equal, else ±inf."""
    if reference == 0.0:
        return 0.0 if value == 0.0 else math.copysign(math.inf, value)
    return (value - reference) / abs(reference)


def compare(value: float, reference: Reference, tolerance: Tolerance
            ) -> tuple[float, float, str, str]:
    """Compare one value with one reference: returns (abs_error, rel_error, verdict, reason)."""
    abs_error, rel_error = errors(value, reference.value)
    if not reference.valid:
        return abs_error, rel_error, "not-comparable", (reference.reason or
                                                        "outside the reference's validity")
    if not _is_finite(reference.value):
        return abs_error, rel_error, "not-comparable", (reference.reason or
                                                        "no finite reference value")
    if not _is_finite(value):
        return abs_error, rel_error, "fail", "not measured (the run gave no finite value)"
    err = rel_error if tolerance.kind == "rel" else abs_error
    if err <= tolerance.value:
        return abs_error, rel_error, "pass", ""
    if tolerance.kind == "rel":
        why = f"relative error {rel_error:.3g} above the tolerance {tolerance.value:g}"
    else:
        why = f"absolute error {abs_error:.3g} above the tolerance {tolerance.value:g}"
    return abs_error, rel_error, "fail", why


def informative(reason: str, why: str = "") -> tuple[str, str]:
    """(verdict, reason) of a value beyond an informative reference's tolerance (a reference a
    correct solver need not meet): ``not-comparable``, the failure's ``reason`` kept and ``why``
    the reference is informative added."""
    return "not-comparable", (f"informative reference, not a pass/fail criterion: {reason}"
                              + (f" ({why})" if why else ""))


def make_check(*, case: str, variant: str, engine: str, observable: str, value: float | None,
               reference: Reference, tolerance: Tolerance,
               not_comparable_reason: str = "", not_measured_reason: str = "") -> Check:
    """The Check row of :func:`compare`, optionally forced to ``not-comparable`` (an engine whose
    model differs from the reference's) and with a case-specific "not measured" reason."""
    abs_error, rel_error, verdict, reason = compare(
        math.nan if value is None else value, reference, tolerance)
    if not_comparable_reason and verdict in ("pass", "fail"):
        verdict, reason = "not-comparable", not_comparable_reason
    elif reference.informative and verdict == "fail" and _is_finite(value):
        verdict, reason = informative(reason, reference.reason)
    elif verdict == "fail" and not _is_finite(value) and not_measured_reason:
        reason = f"not measured: {not_measured_reason}"
    return Check(case=case, variant=variant, engine=engine, observable=observable,
                 value=value, reference=reference.value, reference_kind=reference.kind,
                 abs_error=abs_error, rel_error=rel_error, tolerance=tolerance.value,
                 tolerance_kind=tolerance.kind, verdict=verdict, reason=reason)


def error_check(*, case: str, variant: str, engine: str, observable: str, reason: str,
                reference: Reference | None = None, tolerance: Tolerance | None = None
                ) -> Check:
    """An ``error`` row: the observable should exist but could not be produced."""
    return Check(case=case, variant=variant, engine=engine, observable=observable, value=None,
                 reference=None if reference is None else reference.value,
                 reference_kind="theory" if reference is None else reference.kind,
                 abs_error=None, rel_error=None,
                 tolerance=None if tolerance is None else tolerance.value,
                 tolerance_kind=None if tolerance is None else tolerance.kind,
                 verdict="error", reason=reason or "error")


def status_checks(*, case: str, variant: str, engine: str, observables: Iterable[str],
                  verdict: str, reason: str, references: dict[str, Reference] | None = None,
                  tolerances: dict[str, Tolerance] | None = None) -> list[Check]:
    """One row per observable with the same verdict and reason (a run that did not produce
    anything: ``unsupported`` or ``error``), references and tolerances filled in when known."""
    references, tolerances = references or {}, tolerances or {}
    rows = []
    for name in observables:
        ref, tol = references.get(name), tolerances.get(name)
        rows.append(Check(case=case, variant=variant, engine=engine, observable=name,
                          value=None, reference=None if ref is None else ref.value,
                          reference_kind="theory" if ref is None else ref.kind,
                          abs_error=None, rel_error=None,
                          tolerance=None if tol is None else tol.value,
                          tolerance_kind=None if tol is None else tol.kind,
                          verdict=verdict, reason=reason))
    return rows


def unsupported_checks(*, case: str, variant: str, engine: str, observables: Iterable[str],
                       reason: str, **kw: Any) -> list[Check]:
    """``unsupported`` rows: the engine cannot express this scenario (the reason says why)."""
    return status_checks(case=case, variant=variant, engine=engine, observables=observables,
                         verdict="unsupported", reason=reason, **kw)


def error_checks(*, case: str, variant: str, engine: str, observables: Iterable[str],
                 reason: str, **kw: Any) -> list[Check]:
    """``error`` rows: the run errored, timed out, was interrupted or went unstable."""
    return status_checks(case=case, variant=variant, engine=engine, observables=observables,
                         verdict="error", reason=reason, **kw)


def stability_check(*, case: str, variant: str, engine: str, status: str) -> Check:
    """The row of a variant run above the critical time step, which must blow up: value the
    run's status, reference ``unstable``; ``pass`` when the blow-up was detected."""
    unstable = status == "unstable"
    return Check(case=case, variant=variant, engine=engine, observable="stability",
                 value=status, reference="unstable", reference_kind="theory", abs_error=None,
                 rel_error=None, tolerance=None, tolerance_kind="abs",
                 verdict="pass" if unstable else "fail",
                 reason="" if unstable else "dt above the critical time step should blow up; "
                 f"run status was {status}")
