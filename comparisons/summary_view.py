"""How a summary is read for the reports: its cases, engines, verdict counts, and numbers and
checks as text (shared by the Markdown, JUnit and HTML writers)."""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .curves import resolve_run_dir
from .pairwise import ENGINE_PREFIX, is_cross_engine, is_published

VERDICTS = ("pass", "fail", "error", "not-comparable", "unsupported")
#: Severity for colouring a cell by its worst verdict.
SEVERITY = {"pass": 0, "unsupported": 1, "not-comparable": 2, "fail": 3, "error": 4}
#: The order of the rows of a check table: what needs attention, what passed, then what could
#: not be judged (:data:`NOT_JUDGED`, listed collapsed).
TABLE_ORDER = ("error", "fail", "pass", "not-comparable", "unsupported")
NOT_JUDGED = ("not-comparable", "unsupported")
#: The verdict of an engine pair from its two directions: the first of these either has.
PAIR_PRECEDENCE = ("error", "fail", "unsupported", "not-comparable", "pass")
#: The ``translation`` parameter of a pitfall demonstration (each engine's manual defaults).
PITFALL_TRANSLATION = "naive"


def fmt_num(x: Any, digits: int = 6) -> str:
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, float):
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return f"{x:.{digits}g}"
    return str(x)


def fmt_rel(x: Any) -> str:
    return "—" if x is None else f"{float(x):.3%}".replace("%", " %")


def fmt_pct(x: Any) -> str:
    """A relative error in percent to two significant digits (0.079 %, 0.33 %, 1.2e-07 %): the
    accuracy table compares magnitudes, which a fixed number of decimals hides."""
    return "—" if x is None else f"{100 * float(x):.2g} %"


def fmt_error(x: Any, kind: str | None) -> str:
    """An error of the kind its tolerance is about: relative in percent (:func:`fmt_pct`),
    absolute as a difference in the observable's unit (Δ 0.0012)."""
    if x is None or kind == "rel":
        return fmt_pct(x)
    return f"Δ {float(x):.2g}"


def fmt_tol(check: Mapping[str, Any]) -> str:
    tol = check.get("tolerance")
    if tol is None:
        return "—"
    return fmt_rel(tol) if check.get("tolerance_kind") == "rel" else f"±{fmt_num(tol, 3)}"


def ordered(values: Iterable[str]) -> list[str]:
    return list(dict.fromkeys(values))


def cases_of(summary: Mapping[str, Any]) -> list[str]:
    return ordered([r["case"] for r in summary["runs"]] + [c["case"] for c in summary["checks"]])


def engines_of(summary: Mapping[str, Any]) -> list[str]:
    return ordered([r["engine"] for r in summary["runs"]] +
                   [c["engine"] for c in summary["checks"]])


def verdict_counts(checks: Iterable[Mapping[str, Any]]) -> dict[str, int]:
    counts = {v: 0 for v in VERDICTS}
    for c in checks:
        counts[c["verdict"]] = counts.get(c["verdict"], 0) + 1
    return counts


def worst(counts: Mapping[str, int]) -> str | None:
    present = [v for v, n in counts.items() if n]
    return max(present, key=lambda v: SEVERITY.get(v, 5)) if present else None


def check_family(check: Mapping[str, Any]) -> str:
    """``theory`` (a run against its case's reference), ``engine`` and ``curve`` (between
    engines) or ``published`` (a figure's runs against a published curve)."""
    if str(check["observable"]).startswith("curve:"):
        return "curve"
    if is_published(check):
        return "published"
    return "engine" if is_cross_engine(check) else "theory"


# --- what is judged, and how a matrix cell is coloured ------------------------------------
def pitfall_variants(summary: Mapping[str, Any]) -> set[tuple[str, str]]:
    """(case, variant) of the pitfall demonstrations: runs given each engine's manual defaults
    (``translation`` = :data:`PITFALL_TRANSLATION`). They are wrong on purpose, so they never
    count for an engine's accuracy or its matrix cell."""
    return {(r["case"], r["variant"]) for r in summary.get("runs", [])
            if (r.get("params") or {}).get("translation") == PITFALL_TRANSLATION}


def judged_checks(summary: Mapping[str, Any]) -> list[Mapping[str, Any]]:
    """The checks of the summary outside the pitfall demonstrations, in its order."""
    pitfalls = pitfall_variants(summary)
    return [c for c in summary["checks"] if (c["case"], c["variant"]) not in pitfalls]


def cell_verdict(counts: Mapping[str, int]) -> str | None:
    """The colour of a matrix cell or of an agreement row: ``error`` or ``fail`` when some check
    has it; else ``pass`` when any passed — variants an engine could not run and observables
    that cannot be judged are named beside the passes, they do not turn them amber; else the
    worst of what is left (all unsupported, or all not comparable)."""
    for verdict in ("error", "fail", "pass"):
        if counts.get(verdict):
            return verdict
    return worst(counts)


def table_order(checks: Iterable[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    """Check rows in :data:`TABLE_ORDER` (stable within a verdict)."""
    rank = {v: k for k, v in enumerate(TABLE_ORDER)}
    return sorted(checks, key=lambda c: rank.get(c["verdict"], len(rank)))


@dataclass(frozen=True)
class Cell:
    """One matrix cell: verdict counts, over how many variants, and in how many of those the
    engine (or one engine of the pair) could not run the scenario."""

    counts: Mapping[str, int]
    variants: int
    unsupported_variants: int

    @property
    def verdict(self) -> str | None:
        return cell_verdict(self.counts)


def _cell(verdicts_by_variant: Mapping[str, list[str]]) -> Cell:
    counts = {v: 0 for v in VERDICTS}
    for verdicts in verdicts_by_variant.values():
        for v in verdicts:
            counts[v] = counts.get(v, 0) + 1
    return Cell(counts, len(verdicts_by_variant),
                sum("unsupported" in vs for vs in verdicts_by_variant.values()))


def matrix(summary: Mapping[str, Any]) -> dict[tuple[str, str], Cell]:
    """(case, engine) -> the verdicts of that engine's own runs against theory (pitfall
    demonstrations left out). The comparisons between engines are in :func:`pair_matrix`."""
    cells: dict[tuple[str, str], dict[str, list[str]]] = {}
    for c in judged_checks(summary):
        if check_family(c) == "theory":
            cells.setdefault((c["case"], c["engine"]), {}).setdefault(
                c["variant"], []).append(c["verdict"])
    return {key: _cell(by_variant) for key, by_variant in cells.items()}


def engine_pair(check: Mapping[str, Any], engines: Sequence[str]) -> tuple[str, str]:
    """The two engines of a cross-engine check, in the order of ``engines``."""
    pair = (check["engine"], str(check["reference_kind"])[len(ENGINE_PREFIX):])
    rank = {e: k for k, e in enumerate(engines)}
    return tuple(sorted(pair, key=lambda e: (rank.get(e, len(rank)), e)))  # type: ignore[return-value]


def pair_groups(checks: Iterable[Mapping[str, Any]], engines: Sequence[str]
                ) -> dict[tuple[str, str, str, tuple[str, str]], list[Mapping[str, Any]]]:
    """(case, variant, observable, engine pair) -> its cross-engine rows (scalar and curve).
    The rows are stored once per direction (A against B and B against A); grouped here, each
    pair is one comparison."""
    groups: dict[tuple[str, str, str, tuple[str, str]], list[Mapping[str, Any]]] = {}
    for c in checks:
        if check_family(c) in ("engine", "curve"):
            groups.setdefault((c["case"], c["variant"], c["observable"],
                               engine_pair(c, engines)), []).append(c)
    return groups


def pair_verdict(rows: Iterable[Mapping[str, Any]]) -> str:
    """The verdict of one engine pair from its rows in both directions: the first of
    :data:`PAIR_PRECEDENCE` that either has (a value missing on one side fails in one direction
    only; an unsupported run is unsupported from its side, not comparable from the other)."""
    verdicts = {r["verdict"] for r in rows}
    return next((v for v in PAIR_PRECEDENCE if v in verdicts), "not-comparable")


def pair_matrix(summary: Mapping[str, Any]) -> dict[tuple[str, tuple[str, str]], Cell]:
    """(case, engine pair) -> the verdicts of the comparisons between the two engines, each
    (variant, observable) once (pitfall demonstrations left out)."""
    engines = engines_of(summary)
    cells: dict[tuple[str, tuple[str, str]], dict[str, list[str]]] = {}
    for (case, variant, _, pair), rows in pair_groups(judged_checks(summary), engines).items():
        cells.setdefault((case, pair), {}).setdefault(variant, []).append(pair_verdict(rows))
    return {key: _cell(by_variant) for key, by_variant in cells.items()}


def pairs_of(engines: Sequence[str]) -> list[tuple[str, str]]:
    """Every pair of ``engines`` once, in their order."""
    return [(a, b) for k, a in enumerate(engines) for b in engines[k + 1:]]


def cell_parts(cell: Cell) -> list[tuple[str, str]]:
    """What a matrix cell says, as (verdict, text): the count of each verdict but
    ``unsupported``, then the variants that could not run ("unsupported in 2 of 24 variants"),
    which say more than the count of their checks."""
    parts = [(v, f"{cell.counts[v]} {v}") for v in ("fail", "error", "pass", "not-comparable")
             if cell.counts.get(v)]
    if cell.unsupported_variants:
        parts.append(("unsupported", f"unsupported in {cell.unsupported_variants} of "
                                     f"{cell.variants} variant{'s' if cell.variants != 1 else ''}"))
    return parts


def counts_text(counts: Mapping[str, int]) -> str:
    return ", ".join(f"{n} {v}" for v, n in counts.items() if n) or "no checks"


def run_link(run: Mapping[str, Any], out_dir: Path) -> str | None:
    """The run directory relative to the report, or None."""
    d = resolve_run_dir(run, out_dir)
    if d is None:
        return None
    return Path(os.path.relpath(d.resolve(), Path(out_dir).resolve())).as_posix() + "/"


def check_message(c: Mapping[str, Any]) -> str:
    """The numbers of a check in one line (used by junit and the HTML titles)."""
    parts = [f"{c['observable']} = {fmt_num(c.get('value'))}",
             f"{c['reference_kind']} {fmt_num(c.get('reference'))}"]
    if c.get("abs_error") is not None:
        parts.append(f"abs error {fmt_num(c['abs_error'], 4)}")
    if c.get("rel_error") is not None:
        parts.append(f"rel error {fmt_rel(c['rel_error'])}")
    parts.append(f"tolerance {fmt_tol(c)} ({c.get('tolerance_kind')})")
    text = ", ".join(parts)
    return f"{text}: {c['reason']}" if c.get("reason") else text
