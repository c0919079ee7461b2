"""Agreement with published results: each engine's points of a paper's figure against the
published curve, scored as the source scores them (the fourth family of check rows,
docs/contracts.md#check).

A case declares the score with its figure (:class:`comparisons.declarations.FigureScore`): the
reference curve, the part of the figure it covers, how points are paired with it and the
tolerance. The error is the normalised L1 error of Kratos's Chung & Ooi benchmark
(``Chung_Ooi_class.py``, ``ComputeRelativeError``),

    ε = Σ |y − y_ref| / Σ |y_ref|

over the engine's points in the scored part, each paired with the reference point within
``match`` of its x (Kratos's Test 4: 0.5°, the runs sit at the digitised angles) or, without
``match``, with the curve interpolated linearly at its x (inside the curve's x range only).

One row per (figure score, engine): ``variant`` the score's key, ``observable``
``published:<quantity>``, ``reference_kind`` ``published:<source>``, ``value`` Σ|y| and
``reference`` Σ|y_ref| over the paired points, ``abs_error`` Σ|y − y_ref|, ``rel_error`` ε,
which decides against the ``rel`` tolerance. Fewer than two paired points: ``not-comparable``.
An informative score (a curve a correct solver need not meet) turns a ``fail`` into
``not-comparable`` with its numbers and the reason.

Kept free of workbench imports, like the rest of comparisons/.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .declarations import FigureScore, declarations_of
from .pairwise import check_row

PUBLISHED_PREFIX = "published:"
#: a score needs at least this many paired points
MIN_POINTS = 2


def is_published(check: Mapping[str, Any]) -> bool:
    return str(check.get("reference_kind") or "").startswith(PUBLISHED_PREFIX)


def paired_points(reference_x: Sequence[float], reference_y: Sequence[float],
                  x: Sequence[float], y: Sequence[float], match: float | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
    """(y, y_ref) of the points (x, y) paired with a reference curve: with ``match``, each
    reference point with the nearest point within ``match`` of its x (one point per reference
    point, as Kratos pairs them); without, each point inside the curve's x range with the curve
    interpolated linearly at its x. Points with a non-finite x or y are left out."""
    xs, ys = np.asarray(x, float), np.asarray(y, float)
    keep = np.isfinite(xs) & np.isfinite(ys)
    xs, ys = xs[keep], ys[keep]
    rx, ry = np.asarray(reference_x, float), np.asarray(reference_y, float)
    if match is not None:
        got, ref = [], []
        for xr, yr in zip(rx, ry, strict=True):
            near = np.flatnonzero(np.abs(xs - xr) <= match)
            if near.size:
                got.append(ys[near[np.argmin(np.abs(xs[near] - xr))]])
                ref.append(yr)
        return np.array(got), np.array(ref)
    order = np.argsort(rx)
    inside = (xs >= rx.min()) & (xs <= rx.max()) if rx.size else np.zeros(xs.size, bool)
    return ys[inside], np.interp(xs[inside], rx[order], ry[order])


def normalised_l1_error(reference_x: Sequence[float], reference_y: Sequence[float],
                        x: Sequence[float], y: Sequence[float], match: float | None = None
                        ) -> float:
    """ε = Σ|y − y_ref| / Σ|y_ref| over the points paired by :func:`paired_points`; NaN when
    none is paired."""
    got, ref = paired_points(reference_x, reference_y, x, y, match)
    scale = float(np.abs(ref).sum())
    return float(np.abs(got - ref).sum() / scale) if got.size and scale > 0.0 else math.nan


def _in_part(x: float, score: FigureScore) -> bool:
    return (math.isfinite(x) and (score.x_min is None or x >= score.x_min)
            and (score.x_max is None or x <= score.x_max))


def score_rows(case: str, points: Sequence[tuple[float, str, float | None]],
               score: FigureScore, engines: Sequence[str]) -> list[dict[str, Any]]:
    """The rows of one score: one per engine with points in the figure (module docstring)."""
    rows = []
    for engine in engines:
        mine = [(x, y) for x, e, y in points if e == engine and _in_part(x, score)
                and y is not None and math.isfinite(y)]
        got, ref = paired_points(score.x, score.y, [p[0] for p in mine],
                                 [p[1] for p in mine], score.match)
        common = dict(case=case, variant=score.key, engine=engine,
                      observable=score.observable, reference_kind=score.kind,
                      tolerance=score.tolerance, tolerance_kind="rel")
        if got.size < MIN_POINTS or not float(np.abs(ref).sum()) > 0.0:
            rows.append(check_row(**common, verdict="not-comparable", reason=(
                f"{got.size} of its points pair with {score.label} (at least {MIN_POINTS} "
                "needed)")))
            continue
        value, reference = float(np.abs(got).sum()), float(np.abs(ref).sum())
        difference = float(np.abs(got - ref).sum())
        error = difference / reference
        verdict, reason = "pass", ""
        if error > score.tolerance:
            verdict = "fail"
            reason = (f"normalised L1 error {error:.3g} over {got.size} points above the "
                      f"tolerance {score.tolerance:g} against {score.label}")
            if score.informative:
                verdict = "not-comparable"
                reason = (f"informative reference, not a pass/fail criterion: {reason}"
                          + (f" ({score.reason})" if score.reason else ""))
        rows.append(check_row(**common, value=value, reference=reference,
                              abs_error=difference, rel_error=error, verdict=verdict,
                              reason=reason))
    return rows


def figure_checks(summary: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Every declared figure score of the summary's cases, for every engine with points in the
    figure, in the order of the cases, figures and scores."""
    out = []
    for name, declared in declarations_of(summary).items():
        for figure in declared.figures:
            engines = list(dict.fromkeys(e for _, e, _ in figure.points))
            for score in figure.scores:
                out += score_rows(name, figure.points, score, engines)
    return out


__all__ = ["PUBLISHED_PREFIX", "figure_checks", "is_published", "normalised_l1_error",
           "paired_points", "score_rows"]
