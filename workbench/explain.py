"""What ``workbench explain`` says beyond the parameters, the theory and the time step: the table of
the equivalent quantities each engine receives for the case's focus contact, and why they agree
(docs/guide.md#reading-workbench-explain).

The numbers come from :mod:`workbench.equivalents` (the scenario's column) and each adapter's
``contact_equivalents`` (the engine's rules applied to its plan); this module only lays them out
and compares them. Pure: the command does the probing and planning.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from comparisons.checks import relative_difference
from comparisons.declarations import Focus

from .engines.base import Engine, Plan
from .engines.naive import NAIVE_KEY
from .equivalents import (
    AGREEMENT_RTOL,
    NOT_STATED,
    QUANTITIES,
    Contact,
    Equivalents,
    disagrees,
    scenario_equivalents,
)
from .scenario import Scenario

#: The scenario's column heading (the engines' are their names).
SCENARIO = "scenario"
#: The width the explanations are wrapped to.
WIDTH = 100
#: The row of the damping input each column is handed.
HANDED_LABEL = "handed over"


@dataclass(frozen=True)
class Column:
    """One column of the table: its heading, its quantities (``NOT_STATED`` when there are
    none), why there are none (an engine that cannot run the scenario, an adapter that states
    none) and the note of a naive translation."""

    name: str
    equivalents: Equivalents = NOT_STATED
    reason: str = ""
    note: str = ""


def focus_contact(focus: Focus | None) -> Contact | None:
    """The contact of a case's focus: its sphere against its wall or partner, or None."""
    if focus is None or (focus.wall_id is None and focus.partner_id is None):
        return None
    return Contact(focus.sphere_id, focus.wall_id, focus.partner_id)


def time_step_warning(dt_s: float, dt_crit_s: float, force_dt: bool) -> str:
    """The warning of a step above dt_crit, which ``explain`` explains instead of refusing."""
    head = (f"warning: dt = {dt_s:.6g} s is {dt_s / dt_crit_s:.3g} × dt_crit = {dt_crit_s:.6g} s: "
            "the run would blow up; ")
    if force_dt:
        return head + "`workbench run` runs it (force_dt=true) and expects the blow-up"
    return head + "`workbench run` refuses it unless force_dt=true"


def _number(value: float) -> str:
    return f"{value + 0.0:.6g}"


def difference_text(value: float, reference: float) -> str:
    """A flagged cell's mark: ≠ and the relative difference (a percentage when large)."""
    rel = relative_difference(value, reference)
    if math.isinf(rel):
        return f"≠ (scenario {_number(reference)})"
    return f"≠ {rel:+.2%}" if abs(rel) >= 1e-4 else f"≠ {rel:+.1e}"


def _cell(column: Column, key: str, reference: float | None) -> str:
    values = column.equivalents.values
    if key not in values:
        return "—"
    value = values[key]
    if reference is None or not disagrees(value, reference):
        return _number(value)
    return f"{_number(value)} {difference_text(value, reference)}"


def _handed_cell(handed: Mapping[str, float]) -> str:
    return ", ".join(f"{name} = {_number(v)}" for name, v in handed.items()) or "—"


def _rows(columns: Sequence[Column], hooke: bool) -> list[tuple[str, str]]:
    """(key, label) of every quantity some column states, in ``QUANTITIES`` order."""
    stated = {k for c in columns for k in c.equivalents.values}
    out = []
    for q in QUANTITIES:
        if q.key in stated:
            label, _ = q.shown(hooke)
            out.append((q.key, f"{label} [{q.unit}]" if q.unit != "1" else label))
    return out


def table_lines(columns: Sequence[Column], hooke: bool) -> list[str]:
    """The aligned table: a row per quantity, the scenario's column first, each engine cell
    farther than ``AGREEMENT_RTOL`` from the scenario's marked ≠ with the difference."""
    reference = columns[0].equivalents.values
    shown = [c for c in columns if c.equivalents.stated]
    grid = [["quantity", *(c.name for c in shown)]]
    for key, label in _rows(shown, hooke):
        ref = reference.get(key)
        grid.append([label, *(_cell(c, key, None if c is columns[0] else ref) for c in shown)])
    grid.append([HANDED_LABEL, *(_handed_cell(c.equivalents.handed) for c in shown)])
    widths = [max(len(row[k]) for row in grid) for k in range(len(grid[0]))]
    return ["  " + "  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip()
            for row in grid]


def _wrapped(head: str, text: str, indent: int) -> list[str]:
    """``text`` after ``head`` (padded to ``indent``), wrapped at ``WIDTH`` under itself."""
    head = head.ljust(indent) if len(head) < indent else head + " "
    return textwrap.wrap(text, WIDTH, initial_indent=head, subsequent_indent=" " * indent,
                         break_on_hyphens=False)


def _verdict(value: float | None, reference: float | None) -> str:
    if value is None or reference is None:
        return ""
    if not disagrees(value, reference):
        return " — agrees"
    return f" — differs: {difference_text(value, reference)}"


def why_lines(columns: Sequence[Column], hooke: bool) -> list[str]:
    """Per quantity its formula, then the scenario's reason for its value and each engine's
    rule applied to what it is given, with the verdict (the scenario's value, or ≠)."""
    scenario = columns[0]
    engines = [c for c in columns[1:] if c.equivalents.stated]
    indent = 4 + max(len(c.name) for c in [scenario, *engines]) + 2
    quantities = {q.key: q for q in QUANTITIES}
    out: list[str] = []
    for key, _ in _rows([scenario, *engines], hooke):
        ref = scenario.equivalents.values.get(key)
        label, formula = quantities[key].shown(hooke)
        unit = "" if quantities[key].unit == "1" else f" {quantities[key].unit}"
        value = f" = {_number(ref)}{unit}" if ref is not None else ""
        out += _wrapped(f"  {label}{value}:", formula, 4)
        out += _wrapped(f"    {scenario.name}", scenario.equivalents.rules.get(key, ""), indent)
        for c in engines:
            rule = c.equivalents.rules.get(key, "(its adapter states no rule)")
            out += _wrapped(f"    {c.name}", rule + _verdict(c.equivalents.values.get(key), ref),
                            indent)
    return out


def agreement_lines(columns: Sequence[Column]) -> list[str]:
    """Which engines' inputs reproduce the scenario's contact to ``AGREEMENT_RTOL``, which
    quantities of the others differ and by how much, why an engine has no column, and the note
    of each naive translation."""
    reference = columns[0].equivalents.values
    labels = {q.key: q.label for q in QUANTITIES}
    agree, out = [], []
    for c in columns[1:]:
        if not c.equivalents.stated:
            out += _wrapped(f"  {c.name}:", c.reason or "its adapter states no equivalents", 4)
            continue
        off = [f"{labels[k]} {difference_text(v, reference[k])}"
               for k, v in c.equivalents.values.items()
               if k in reference and disagrees(v, reference[k])]
        if off:
            out += _wrapped(f"  {c.name}:", "differs from the scenario in " + ", ".join(off)
                            + " (its rules above say why)", 4)
        else:
            agree.append(c.name)
    if agree:
        out[:0] = _wrapped(f"  {', '.join(agree)}:", f"every quantity equals the scenario's to "
                           f"{AGREEMENT_RTOL:g} (relative): each engine's own rules, applied to "
                           "what it is handed, give the contact the scenario means", 4)
    for c in columns[1:]:
        if c.note:
            out += _wrapped(f"  {c.name}:", f"naive translation: {c.note}", 4)
    return out


def scenario_column(scenario: Scenario, contact: Contact) -> Column:
    """The column of what the physics means (:func:`equivalents.scenario_equivalents`)."""
    return Column(SCENARIO, scenario_equivalents(scenario, contact))


def engine_column(engine: Engine, plan: Plan | None, contact: Contact, reason: str = ""
                  ) -> Column:
    """An engine's column: its adapter's ``contact_equivalents`` of its plan, with the note of
    a naive translation; without a plan (``reason``: why not) an empty one."""
    if plan is None:
        return Column(engine.name, reason=reason)
    return Column(engine.name, engine.contact_equivalents(plan, contact), reason,
                  str(plan.native.get(NAIVE_KEY, "")))
