"""A pitfall a case demonstrates: the input a user would write, run beside the faithful one
(the ``pitfalls`` suite; docs/guide.md#the-pitfalls-suite).

Two kinds, one shape:

* a *translation* pitfall sets ``translation=naive``: every engine is handed what its manual's
  defaults make of the same physical words (each adapter's ``naive_input``);
* a *modelling* pitfall changes the scenario the way a user's shortcut does (a Hooke spring
  from a Hertz E, density scaling, a step above the critical one): every engine then runs that
  scenario faithfully, and its own checks pass; the pitfall is the distance from the physics the
  user meant.

Either way the pitfalls table judges the naive runs against the *faithful* variant's theory
reference, so "naive deviations are the result": it shows each engine's error and the reason.
A translation pitfall's own checks are ``not-comparable``; a modelling pitfall's naive variant
keeps its checks against its own theory (which it passes: the engines do what they are told).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Pitfall:
    """``faithful``: the ``--set`` overrides of the variant that means the physics; ``naive``:
    the overrides the naive variant adds to them, from the faithful variant's resolved
    parameters (so a derived value, e.g. a stiffness from the modulus, is computed, not
    copied); ``observables``:
    the ones the pitfall moves; ``reason``: why, in one sentence."""

    name: str
    title: str
    observables: tuple[str, ...]
    reason: str
    naive: Callable[[Mapping[str, Any]], Mapping[str, str]]
    faithful: Mapping[str, str] = field(default_factory=dict)


def naive_translation(params: Mapping[str, Any]) -> Mapping[str, str]:
    """The naive overrides of a translation pitfall (added to the faithful ones)."""
    return {"translation": "naive"}
