"""Agreement with published results: each engine's points of a paper's figure against the
published curve, scored as the source scores them (the ``published`` family of check rows,
docs/contracts.md#check).

A case declares the score with its figure (:class:`comparisons.declarations.FigureScore`): the
reference curve, the part of the figure it covers, how points are paired with it and the
tolerance. The error is the normalised L1 error of Kratos's Chung & Ooi benchmark
(``Chung_Ooi_class.py``, ``ComputeRelativeError``),

    ε = Σ |y − y_ref| / Σ |y_ref|

over the engine's points in the scored part, each paired with the reference point within
``match`` of its x (Kratos's Test 4: 0.5°, the runs sit at the digitised angles) or, without
``match``, with the curve interpolated linearly at its x (inside the curve's x range only).

One row per (figure score, engine): ``variant`` the score's key (``figure=<name>``: a group of
runs), ``observable`` ``published:<quantity>``, ``reference_kind`` ``published:<source>``,
``value`` Σ|y| and ``reference`` Σ|y_ref| over the paired points, ``abs_error`` Σ|y − y_ref|,
``rel_error`` ε, which decides against the ``rel`` tolerance; the reason says over how many
points. ``not-comparable`` instead: fewer than :data:`MIN_POINTS` paired points, a reference
without finite values, or two points of one engine at one x (runs of different physics in one
figure). An informative score (a curve a correct solver need not meet) turns a ``fail`` into
``not-comparable`` with its numbers and the reason (comparisons.checks.informative).

Kept free of workbench imports, like the rest of comparisons/.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .checks import informative
from .declarations import SCORE_VARIANT_PREFIX, FigureDeclaration, FigureScore, declarations_of
from .pairwise import check_row, is_published

#: a score needs at least this many paired points
MIN_POINTS = 2


def paired_points(reference_x: Sequence[float], reference_y: Sequence[float],
                  x: Sequence[float], y: Sequence[float], match: float | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
    """(y, y_ref) of the points (x, y) paired with a reference curve: with ``match``, each
    reference point with the nearest point within ``match`` of its x (one point per reference
    point, as Kratos pairs them); without, each point inside the curve's x range with the curve
    interpolated linearly at its x (the ends within 1e-9 of the curve's extent count as inside).
    Points with a non-finite x or y are left out, and so are reference points with a non-finite
    value."""
    xs, ys = np.asarray(x, float), np.asarray(y, float)
    keep = np.isfinite(xs) & np.isfinite(ys)
    xs, ys = xs[keep], ys[keep]
    rx, ry = np.asarray(reference_x, float), np.asarray(reference_y, float)
    good = np.isfinite(rx) & np.isfinite(ry)
    rx, ry = rx[good], ry[good]
    if match is not None:
        got, ref = [], []
        for xr, yr in zip(rx, ry, strict=True):
            near = np.flatnonzero(np.abs(xs - xr) <= match)
            if near.size:
                got.append(ys[near[np.argmin(np.abs(xs[near] - xr))]])
                ref.append(yr)
        return np.array(got, float), np.array(ref, float)
    if not rx.size:
        return np.zeros(0), np.zeros(0)
    order = np.argsort(rx, kind="stable")
    # a point on the curve's last x up to rounding (X computed as 24.000000000000004 on a curve
    # digitised to 24) is inside it
    slack = 1e-9 * float(np.abs(rx).max())
    inside = (xs >= rx.min() - slack) & (xs <= rx.max() + slack)
    return ys[inside], np.interp(xs[inside], rx[order], ry[order])


@dataclass(frozen=True)
class L1Error:
    """Σ|y|, Σ|y_ref|, Σ|y − y_ref| over ``points`` paired points, and ε = the last over the
    second (NaN without a positive reference sum)."""

    value: float
    reference: float
    difference: float
    points: int

    @property
    def error(self) -> float:
        return self.difference / self.reference if self.reference > 0.0 else math.nan


def l1_error(reference_x: Sequence[float], reference_y: Sequence[float], x: Sequence[float],
             y: Sequence[float], match: float | None = None) -> L1Error:
    """The sums of ε over the points paired by :func:`paired_points`."""
    got, ref = paired_points(reference_x, reference_y, x, y, match)
    return L1Error(float(np.abs(got).sum()), float(np.abs(ref).sum()),
                   float(np.abs(got - ref).sum()), int(got.size))


def normalised_l1_error(reference_x: Sequence[float], reference_y: Sequence[float],
                        x: Sequence[float], y: Sequence[float], match: float | None = None
                        ) -> float:
    """ε = Σ|y − y_ref| / Σ|y_ref| (:func:`l1_error`); NaN when nothing is paired."""
    return l1_error(reference_x, reference_y, x, y, match).error


def _in_part(x: float, score: FigureScore) -> bool:
    return (math.isfinite(x) and (score.x_min is None or x >= score.x_min)
            and (score.x_max is None or x <= score.x_max))


def figure_engines(figure: FigureDeclaration) -> list[str]:
    """The engines with points in a figure, in the order of its points."""
    return list(dict.fromkeys(e for _, e, _ in figure.points))


def score_rows(case: str, figure: FigureDeclaration, score: FigureScore
               ) -> list[dict[str, Any]]:
    """The rows of one score of ``figure``: one per engine with points in it (module
    docstring)."""
    rows = []
    for engine in figure_engines(figure):
        mine = [(x, y) for x, e, y in figure.points if e == engine and _in_part(x, score)
                and y is not None and math.isfinite(y)]
        common = dict(case=case, variant=score.key, engine=engine,
                      observable=score.observable, reference_kind=score.kind,
                      tolerance=score.tolerance, tolerance_kind="rel")
        xs = [p[0] for p in mine]
        if len(set(xs)) < len(xs):
            rows.append(check_row(**common, verdict="not-comparable", reason=(
                f"{len(xs) - len(set(xs))} x value(s) with two points of {engine}: runs of "
                "different physics in one figure")))
            continue
        reference_x, reference_y = score.x, score.y
        if score.match is not None:  # paired point by point: the reference's part alone
            part = [(x, y) for x, y in zip(score.x, score.y, strict=True) if _in_part(x, score)]
            reference_x, reference_y = [p[0] for p in part], [p[1] for p in part]
        e = l1_error(reference_x, reference_y, xs, [p[1] for p in mine], score.match)
        if e.points < MIN_POINTS or not math.isfinite(e.error):
            why = (f"{e.points} of its {len(mine)} points in the part pair with {score.label} "
                   f"(at least {MIN_POINTS} needed)" if e.points < MIN_POINTS else
                   f"{score.label} sums to zero over the paired points")
            rows.append(check_row(**common, verdict="not-comparable", reason=why))
            continue
        over = f"over {e.points} points ({len(mine)} in the part)"
        verdict, reason = "pass", f"normalised L1 error {e.error:.3g} {over}"
        if e.error > score.tolerance:
            verdict = "fail"
            reason = (f"normalised L1 error {e.error:.3g} {over} above the tolerance "
                      f"{score.tolerance:g} against {score.label}")
            if score.informative:
                verdict, reason = informative(reason, score.reason)
        rows.append(check_row(**common, value=e.value, reference=e.reference,
                              abs_error=e.difference, rel_error=e.error, verdict=verdict,
                              reason=reason))
    return rows


def figure_checks(summary: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Every declared figure score of the summary's cases, for every engine with points in the
    figure, in the order of the cases, figures and scores."""
    out = []
    for name, declared in declarations_of(summary).items():
        for figure in declared.figures:
            for score in figure.scores:
                out += score_rows(name, figure, score)
    return out


def published_table(summary: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The reports' table of the scores (after the accuracy table): one entry per declared
    score with rows, in the summary's order — case, score key, the figure's name (the key
    without its ``figure=``), observable, the curve's label, tolerance, informative, and per
    engine its row (None where it has none)."""
    rows = {(c["case"], c["variant"], c["engine"]): c for c in summary.get("checks", [])
            if is_published(c)}
    out = []
    for name, declared in declarations_of(summary).items():
        for figure in declared.figures:
            for score in figure.scores:
                mine = {e: rows.get((name, score.key, e)) for e in figure_engines(figure)}
                if any(mine.values()):
                    out.append({"case": name, "key": score.key,
                                "figure": score.key.removeprefix(SCORE_VARIANT_PREFIX),
                                "observable": score.observable,
                                "label": score.label, "tolerance": score.tolerance,
                                "informative": score.informative, "rows": mine})
    return out


__all__ = ["L1Error", "MIN_POINTS", "figure_checks", "figure_engines", "l1_error",
           "normalised_l1_error", "paired_points", "published_table", "score_rows"]
