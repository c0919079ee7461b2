"""The engine registry: one place lists the engines; each is imported lazily, and one that
cannot load is recorded with its reason instead of breaking the others (an engine that cannot load
never breaks the others).

Besides the built-in engines (``ENGINE_NAMES``), a configuration may name aliases
(``[engines.NAME] adapter = "liggghts"``): a built-in adapter under another name with its own
launch settings, so two builds of one engine run side by side. An engine's ``name`` is what runs,
reports and ``--engine`` show (the alias); its ``adapter`` is the built-in it is, which is what
anything that depends on the kind of engine must read.
"""

from __future__ import annotations

import difflib
import importlib

from ..errors import InputError
from ..profile import Config, Profile, load_config
from .base import Availability, Engine, InputBundle, Support
from .process import RunRecord

ENGINE_NAMES: tuple[str, ...] = ("own", "liggghts", "yade", "lammps")

__all__ = ["ENGINE_NAMES", "Availability", "Engine", "InputBundle", "RunRecord", "Support",
           "get_engine", "all_engines", "check_engine_name", "engine_names"]


def _config(config: Config | None) -> Config:
    """``config``, or the machine's configuration file (profile.config_path) when None."""
    return config if config is not None else load_config(known_engines=ENGINE_NAMES)


def engine_names(config: Config | None = None) -> tuple[str, ...]:
    """Every engine name: the built-in engines, then the configuration's aliases."""
    return ENGINE_NAMES + _config(config).aliases


def check_engine_name(name: str, config: Config | None = None) -> str:
    """``name`` if it is a built-in engine or an alias of ``config`` (None: the machine's
    configuration file), else bad input listing the names there are."""
    names = engine_names(config)
    if name not in names:
        close = difflib.get_close_matches(name, names, n=1)
        hint = f"did you mean {close[0]!r}?" if close else ""
        raise InputError("--engine", name, f"one of {', '.join(names)}", hint)
    return name


class BrokenEngine(Engine):
    """Stands in for an adapter module that failed to import; it is never available."""

    def __init__(self, name: str, error: BaseException, profile: Profile | None = None) -> None:
        self.name = name
        self._adapter = (profile.adapter if profile else "") or name
        super().__init__(profile)
        self._availability = Availability(False, reason=f"adapter failed to load: {error!r}")

    @property
    def adapter(self) -> str:
        return self._adapter


def get_engine(name: str, config: Config | None = None) -> Engine:
    """The engine ``name`` (a built-in or an alias of ``config``; None: the machine's
    configuration file): its adapter class with the name's profile, so an alias's instance
    carries the alias as ``name``."""
    config = _config(config)
    check_engine_name(name, config)
    adapter = config.adapter(name)
    try:
        module = importlib.import_module(f"{__name__}.{adapter}")
    except Exception as exc:  # an adapter that cannot load must not break the others
        return BrokenEngine(name, exc, config.profile(name))
    return module.ENGINE_CLASS(config.profile(name))


def all_engines(config: Config | None = None) -> list[Engine]:
    """Every engine: the built-in ones in ``ENGINE_NAMES`` order, then the aliases."""
    config = _config(config)
    return [get_engine(n, config) for n in engine_names(config)]
