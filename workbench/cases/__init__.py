"""The case registry: the four benchmarks of DESIGN.md, then ``settling`` (the many-sphere
statistical cross-check and the ``workbench bench`` scenario), in a fixed order.

>>> [c.name for c in all_cases()]
['elastic_impact', 'restitution_drop', 'friction_slope', 'bonded_beam_break', 'settling']
"""

from __future__ import annotations

import difflib

from ..errors import InputError
from .base import Case, Observable, Parameter, Reference, Tolerance
from .bonded_beam_break import BondedBeamBreak
from .elastic_impact import ElasticImpact
from .friction_slope import FrictionSlope
from .restitution_drop import RestitutionDrop
from .settling import Settling

__all__ = ["CASES", "Case", "Observable", "Parameter", "Reference", "Tolerance", "all_cases",
           "get_case"]

#: name -> case, in the order the default suite runs them.
CASES: dict[str, Case] = {c.name: c for c in (ElasticImpact(), RestitutionDrop(),
                                               FrictionSlope(), BondedBeamBreak(),
                                               Settling())}


def get_case(name: str) -> Case:
    """The case called ``name``; an unknown name lists the known ones with a did-you-mean."""
    try:
        return CASES[name]
    except KeyError:
        close = difflib.get_close_matches(name, list(CASES), n=1)
        raise InputError("case", name, "one of " + ", ".join(CASES),
                         f"did you mean {close[0]!r}?" if close else "") from None


def all_cases() -> list[Case]:
    return list(CASES.values())
