"""The case registry, found automatically: every module of this package that defines a
:class:`Case` subclass with a ``name`` is a case (a new case is one module here), ordered by the
class's ``order`` (the order the default suite runs them and the report shows them): the four
benchmarks of docs/contracts.md, then ``settling`` (the many-sphere statistical cross-check and
the ``workbench bench`` scenario).

>>> [c.name for c in all_cases()]
['elastic_impact', 'restitution_drop', 'friction_slope', 'bonded_beam_break', 'settling']
"""

from __future__ import annotations

import difflib
import importlib
import pkgutil

from ..errors import InputError
from .base import Case, Observable, Parameter, Reference, Tolerance

__all__ = ["CASES", "Case", "Observable", "Parameter", "Reference", "Tolerance", "all_cases",
           "get_case"]

#: Modules of this package that hold no case.
_NOT_CASES = {"base", "theory"}


def _discover() -> dict[str, Case]:
    found: list[type[Case]] = []
    for info in pkgutil.iter_modules(__path__):
        if info.name in _NOT_CASES or info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        for value in vars(module).values():
            if isinstance(value, type) and issubclass(value, Case) and value is not Case \
                    and value.__module__ == module.__name__ and value.name:
                found.append(value)
    found.sort(key=lambda cls: (cls.order, cls.name))
    cases = {}
    for cls in found:
        if cls.name in cases:
            raise RuntimeError(f"two cases are called {cls.name!r}")
        cases[cls.name] = cls()
    return cases


#: name -> case, in the order the default suite runs them.
CASES: dict[str, Case] = _discover()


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
