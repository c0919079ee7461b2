"""What a case declares for the reports, as data: its physics notes, the curves of interest of
each variant (:class:`Focus`), the theory curves to draw (:class:`Curve`) and, for a sweep, the
curves across it. The workbench's cases produce them (``Case.declare``) and the runner writes them
into ``summary.json`` under ``cases``; comparisons only draws what is declared here and never
guesses which sphere or direction matters, nor restates a formula.

Everything is SI; a curve is a pair of sampled sequences (x, y). The plots choose display units
by figure kind (ms, µm, mm).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

from .pairwise import PUBLISHED_PREFIX

#: The figures a variant's theory curve can belong to (x, y): force–overlap (m, N), force–time
#: and velocity–time (s, N or m/s), load–deflection (m, N); ``sweep`` curves belong to a sweep,
#: ``paper`` curves to a figure drawn in a paper's axes (:class:`FigureDeclaration`).
FIGURES = ("force-overlap", "force-time", "velocity-time", "load-deflection", "sweep", "paper")
#: How a curve is drawn: the theory of the variant, the identity line, an alternative model
#: (e.g. the standard damping law's inflated restitution), a published curve.
STYLES = ("theory", "identity", "alternative", "published")


def _floats(values: Sequence[float]) -> tuple[float, ...]:
    return tuple(float(v) for v in values)


def _finite_or_none(x: float) -> float | None:
    return x if math.isfinite(x) else None


def _samples(values: Sequence[float | None]) -> tuple[float, ...]:
    """A curve's samples read back from strict JSON, where a gap (NaN) was written as null."""
    return tuple(math.nan if v is None else float(v) for v in values)


@dataclass(frozen=True)
class Notes:
    """The physics of a case in two lines: what happens, and the formulas of its references."""

    physics: str
    formula: str = ""


@dataclass(frozen=True)
class Focus:
    """The sphere whose force, overlap and velocity (or displacement) curves a variant's figures
    and the curve checks between engines follow, and along which directions.

    ``wall_id`` or ``partner_id``: the body its overlap is measured against (none: no overlap
    curve). ``quantity``: ``velocity``, or ``displacement`` for quasi-static (Cundall-damped)
    runs whose residual velocities carry no physics. ``not_comparable``: why its curves must not
    be compared between engines (a chaotic many-sphere bed), or ''."""

    sphere_id: int
    force_direction: tuple[float, float, float]
    velocity_direction: tuple[float, float, float]
    wall_id: int | None = None
    partner_id: int | None = None
    quantity: Literal["velocity", "displacement"] = "velocity"
    not_comparable: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {"sphere_id": self.sphere_id, "force_direction": list(self.force_direction),
                "velocity_direction": list(self.velocity_direction), "wall_id": self.wall_id,
                "partner_id": self.partner_id, "quantity": self.quantity,
                "not_comparable": self.not_comparable}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Focus:
        return cls(int(d["sphere_id"]), tuple(d["force_direction"]),
                   tuple(d["velocity_direction"]), d.get("wall_id"), d.get("partner_id"),
                   d.get("quantity", "velocity"), d.get("not_comparable", ""))


@dataclass(frozen=True)
class Curve:
    """One theory curve: samples (x, y) in SI, a legend label and a caption sentence."""

    figure: str
    label: str
    x: tuple[float, ...]
    y: tuple[float, ...]
    caption: str = ""
    style: str = "theory"

    def __post_init__(self) -> None:
        if self.figure not in FIGURES:
            raise ValueError(f"figure must be one of {FIGURES}, got {self.figure!r}")
        if self.style not in STYLES:
            raise ValueError(f"style must be one of {STYLES}, got {self.style!r}")
        object.__setattr__(self, "x", _floats(self.x))
        object.__setattr__(self, "y", _floats(self.y))
        if len(self.x) != len(self.y):
            raise ValueError("a curve needs as many x as y samples")

    def to_dict(self) -> dict[str, Any]:
        return {"figure": self.figure, "label": self.label,
                "x": [_finite_or_none(v) for v in self.x],
                "y": [_finite_or_none(v) for v in self.y], "caption": self.caption,
                "style": self.style}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Curve:
        return cls(d["figure"], d["label"], _samples(d["x"]), _samples(d["y"]),
                   d.get("caption", ""), d.get("style", "theory"))


@dataclass(frozen=True)
class VariantDeclaration:
    variant: str
    focus: Focus | None
    curves: tuple[Curve, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {"variant": self.variant,
                "focus": None if self.focus is None else self.focus.to_dict(),
                "curves": [c.to_dict() for c in self.curves]}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> VariantDeclaration:
        focus = d.get("focus")
        return cls(d["variant"], None if focus is None else Focus.from_dict(focus),
                   tuple(Curve.from_dict(c) for c in d.get("curves") or ()))


@dataclass(frozen=True)
class SweepDeclaration:
    """A sweep of one parameter (the other parameters ``fixed``), and for one observable the
    axis labels and the theory curves across it."""

    param: str
    observable: str
    fixed: Mapping[str, Any]
    x_label: str
    y_label: str
    curves: tuple[Curve, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {"param": self.param, "observable": self.observable, "fixed": dict(self.fixed),
                "x_label": self.x_label, "y_label": self.y_label,
                "curves": [c.to_dict() for c in self.curves]}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> SweepDeclaration:
        return cls(d["param"], d["observable"], dict(d.get("fixed") or {}), d["x_label"],
                   d["y_label"], tuple(Curve.from_dict(c) for c in d.get("curves") or ()))


#: the variant of a figure score's check rows: ``figure=<name>``, a group of runs, in the
#: contract's ``key=value`` variant pattern
SCORE_VARIANT_PREFIX = "figure="


@dataclass(frozen=True)
class FigureScore:
    """How a figure's points are scored against one published curve, as its source scores them
    (comparisons.published.figure_checks): the normalised L1 error Σ|y − y_ref| / Σ|y_ref| over
    the engine's points with x in [``x_min``, ``x_max``] (None: open), each paired with the
    reference point within ``match`` of its x (None: the curve interpolated linearly at x,
    inside the curve's x range), against ``tolerance``. ``key`` is the check rows' variant,
    ``figure=<name>`` (:data:`SCORE_VARIANT_PREFIX`: a group of runs, not one),
    ``observable`` their observable (``published:<quantity>``), ``kind`` their reference_kind
    (``published:<source>``). ``informative``: a curve a correct solver need not meet (the
    reason says why): its error is shown, never a ``fail``."""

    key: str
    observable: str
    kind: str
    label: str
    x: tuple[float, ...]
    y: tuple[float, ...]
    tolerance: float
    x_min: float | None = None
    x_max: float | None = None
    match: float | None = None
    informative: bool = False
    reason: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", _floats(self.x))
        object.__setattr__(self, "y", _floats(self.y))
        for name, prefix in (("key", SCORE_VARIANT_PREFIX), ("observable", PUBLISHED_PREFIX),
                             ("kind", PUBLISHED_PREFIX)):
            if not str(getattr(self, name)).startswith(prefix):
                raise ValueError(f"a figure score's {name} starts with {prefix!r}, "
                                 f"got {getattr(self, name)!r}")
        if len(self.x) != len(self.y):
            raise ValueError(f"a figure score's curve has {len(self.x)} x and {len(self.y)} y")
        if not (math.isfinite(self.tolerance) and self.tolerance >= 0.0):
            raise ValueError(f"a figure score's tolerance is a finite number >= 0, "
                             f"got {self.tolerance!r}")

    def to_dict(self) -> dict[str, Any]:
        return {"key": self.key, "observable": self.observable, "kind": self.kind,
                "label": self.label, "x": [_finite_or_none(v) for v in self.x],
                "y": [_finite_or_none(v) for v in self.y],
                "tolerance": float(self.tolerance), "x_min": self.x_min, "x_max": self.x_max,
                "match": self.match, "informative": self.informative, "reason": self.reason}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> FigureScore:
        def optional(key: str) -> float | None:
            return None if d.get(key) is None else float(d[key])

        return cls(d["key"], d["observable"], d["kind"], d.get("label", ""), _samples(d["x"]),
                   _samples(d["y"]), float(d["tolerance"]), optional("x_min"),
                   optional("x_max"), optional("match"), bool(d.get("informative", False)),
                   d.get("reason", ""))


@dataclass(frozen=True)
class FigureDeclaration:
    """A figure drawn in a paper's axes across the variants that ran (x need not be a
    parameter: Chung & Ooi's incident angle, their normalised X): each engine's points
    (x, engine, y) and the published curves, with the source in the caption; ``scores``: how
    the points are judged against the published curves (:class:`FigureScore`)."""

    key: str
    title: str
    x_label: str
    y_label: str
    points: tuple[tuple[float, str, float | None], ...]
    curves: tuple[Curve, ...] = ()
    caption: str = ""
    scores: tuple[FigureScore, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        out = {"key": self.key, "title": self.title, "x_label": self.x_label,
               "y_label": self.y_label,
               "points": [[_finite_or_none(float(x)), e,
                           None if y is None else _finite_or_none(float(y))]
                          for x, e, y in self.points],
               "curves": [c.to_dict() for c in self.curves], "caption": self.caption}
        if self.scores:
            out["scores"] = [s.to_dict() for s in self.scores]
        return out

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> FigureDeclaration:
        points = tuple((math.nan if x is None else float(x), str(e),
                        None if y is None else float(y)) for x, e, y in d.get("points") or ())
        return cls(d["key"], d.get("title", ""), d.get("x_label", ""), d.get("y_label", ""),
                   points, tuple(Curve.from_dict(c) for c in d.get("curves") or ()),
                   d.get("caption", ""),
                   tuple(FigureScore.from_dict(s) for s in d.get("scores") or ()))


@dataclass(frozen=True)
class PitfallDeclaration:
    """A pitfall the case demonstrates: the input a user would write (``naive_variant``) run
    beside the faithful one (``faithful_variant``); the naive runs' ``observables`` are judged
    against the faithful variant's theory reference. ``reason``: why the naive input is off,
    in one sentence (each engine adds what its own naive input changed)."""

    name: str
    title: str
    faithful_variant: str
    naive_variant: str
    observables: tuple[str, ...]
    reason: str

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "title": self.title,
                "faithful_variant": self.faithful_variant, "naive_variant": self.naive_variant,
                "observables": list(self.observables), "reason": self.reason}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> PitfallDeclaration:
        return cls(d["name"], d.get("title", d["name"]), d["faithful_variant"],
                   d["naive_variant"], tuple(d.get("observables") or ()), d.get("reason", ""))


@dataclass(frozen=True)
class CaseDeclaration:
    name: str
    description: str
    notes: Notes
    variants: tuple[VariantDeclaration, ...] = ()
    sweeps: tuple[SweepDeclaration, ...] = field(default=())
    figures: tuple[FigureDeclaration, ...] = field(default=())
    pitfalls: tuple[PitfallDeclaration, ...] = field(default=())

    def to_dict(self) -> dict[str, Any]:
        out = {"name": self.name, "description": self.description,
               "notes": {"physics": self.notes.physics, "formula": self.notes.formula},
               "variants": [v.to_dict() for v in self.variants],
               "sweeps": [s.to_dict() for s in self.sweeps]}
        if self.figures:  # optional in the schema: summaries without them stay valid
            out["figures"] = [f.to_dict() for f in self.figures]
        if self.pitfalls:  # optional likewise
            out["pitfalls"] = [f.to_dict() for f in self.pitfalls]
        return out

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> CaseDeclaration:
        notes = d.get("notes") or {}
        return cls(d["name"], d.get("description", ""),
                   Notes(notes.get("physics", ""), notes.get("formula", "")),
                   tuple(VariantDeclaration.from_dict(v) for v in d.get("variants") or ()),
                   tuple(SweepDeclaration.from_dict(s) for s in d.get("sweeps") or ()),
                   tuple(FigureDeclaration.from_dict(f) for f in d.get("figures") or ()),
                   tuple(PitfallDeclaration.from_dict(f) for f in d.get("pitfalls") or ()))

    def variant(self, name: str) -> VariantDeclaration | None:
        return next((v for v in self.variants if v.variant == name), None)

    def sweep(self, param: str, observable: str, fixed: Mapping[str, Any]
              ) -> SweepDeclaration | None:
        return next((s for s in self.sweeps if s.param == param and s.observable == observable
                     and dict(s.fixed) == dict(fixed)), None)


def declarations_of(summary: Mapping[str, Any]) -> dict[str, CaseDeclaration]:
    """case name -> its declaration, from a summary's ``cases`` (empty when it has none)."""
    return {d["name"]: CaseDeclaration.from_dict(d) for d in summary.get("cases") or ()}


def find_sweeps(runs: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Groups of variants of one case that differ in exactly one parameter.

    Returns ``[{"param", "fixed": {...}, "variants": [...]}]`` for every parameter p and every
    setting of the other parameters shared by at least two variants with different values of p.
    """
    import json

    params: dict[str, dict[str, Any]] = {}
    for r in runs:
        params.setdefault(r["variant"], dict(r.get("params") or {}))
    if len(params) < 2:
        return []
    names = list(dict.fromkeys(k for p in params.values() for k in p))
    sweeps = []
    for p in names:
        groups: dict[str, list[str]] = {}
        for variant, values in params.items():
            rest = {k: v for k, v in values.items() if k != p}
            groups.setdefault(json.dumps(rest, sort_keys=True, default=str), []).append(variant)
        for key, variants in groups.items():
            distinct = {json.dumps(params[v].get(p), default=str) for v in variants}
            if len(variants) >= 2 and len(distinct) == len(variants):
                sweeps.append({"param": p, "fixed": json.loads(key), "variants": variants})
    return sweeps


#: :func:`sweep_labels` tries sets of at most this many parameters before naming all that differ.
MAX_LABEL_PARAMETERS = 3


def sweep_labels(sweeps: Sequence[Mapping[str, Any]], order: Sequence[str] = ()
                 ) -> list[dict[str, Any]]:
    """For each sweep of :func:`find_sweeps`, the fixed parameters that tell it apart from the
    other sweeps of the same parameter — what its plot title must name so that no two titles
    are equal (empty for the only sweep of its parameter).

    The sweeps of one parameter share one set of names: the fewest parameters (at most
    :data:`MAX_LABEL_PARAMETERS`, the first such set in ``order`` — the case's parameter order,
    which puts the common physics first — then the rest alphabetically) whose values differ
    between every two of them; when no such small set exists, every parameter that differs
    among them."""
    import itertools
    import json

    def key(sweep: Mapping[str, Any], names: Sequence[str]) -> str:
        return json.dumps([sweep["fixed"].get(n) for n in names], default=str)

    names_of: dict[str, list[str]] = {}
    for param in dict.fromkeys(s["param"] for s in sweeps):
        group = [s for s in sweeps if s["param"] == param]
        if len(group) < 2:
            names_of[param] = []
            continue
        present = {n for s in group for n in s["fixed"]}
        names = [n for n in order if n in present] + sorted(present - set(order))
        differing = [n for n in names if len({key(s, [n]) for s in group}) > 1]
        names_of[param] = next(
            (list(c) for k in range(1, min(MAX_LABEL_PARAMETERS, len(differing)) + 1)
             for c in itertools.combinations(differing, k)
             if len({key(s, c) for s in group}) == len(group)), differing)
    return [{n: s["fixed"].get(n) for n in names_of[s["param"]]} for s in sweeps]
