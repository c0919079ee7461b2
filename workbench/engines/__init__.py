"""The engine registry: one place lists the engines; each is imported lazily, and one that
cannot load is recorded with its reason instead of breaking the others (an engine that cannot load
never breaks the others).
"""

from __future__ import annotations

import difflib
import importlib

from ..errors import InputError
from ..profile import Config, load_config
from .base import Availability, Engine, InputBundle, Support
from .process import RunRecord

ENGINE_NAMES: tuple[str, ...] = ("own", "liggghts", "yade", "lammps")

__all__ = ["ENGINE_NAMES", "Availability", "Engine", "InputBundle", "RunRecord", "Support",
           "get_engine", "all_engines", "check_engine_name"]


def check_engine_name(name: str) -> str:
    if name not in ENGINE_NAMES:
        close = difflib.get_close_matches(name, ENGINE_NAMES, n=1)
        hint = f"did you mean {close[0]!r}?" if close else ""
        raise InputError("--engine", name, f"one of {', '.join(ENGINE_NAMES)}", hint)
    return name


class BrokenEngine(Engine):
    """Stands in for an adapter module that failed to import; it is never available."""

    def __init__(self, name: str, error: BaseException) -> None:
        self.name = name
        super().__init__()
        self._availability = Availability(False, reason=f"adapter failed to load: {error!r}")


def get_engine(name: str, config: Config | None = None) -> Engine:
    check_engine_name(name)
    config = config or load_config(known_engines=ENGINE_NAMES)
    try:
        module = importlib.import_module(f"{__name__}.{name}")
    except Exception as exc:  # an adapter that cannot load must not break the others
        return BrokenEngine(name, exc)
    return module.ENGINE_CLASS(config.profile(name))


def all_engines(config: Config | None = None) -> list[Engine]:
    config = config or load_config(known_engines=ENGINE_NAMES)
    return [get_engine(n, config) for n in ENGINE_NAMES]
