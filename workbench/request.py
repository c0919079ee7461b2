"""What a run is asked for, validated before any engine is probed or anything is written:
the engines (named or every available one), the variants a case gets from ``--set`` and
``--sweep``, the output folder, positive integers. The command line and the Python API
(:mod:`workbench.api`) both call these, so bad input reads the same from either; the module
imports nothing heavy, so every command can use it.
"""

from __future__ import annotations

import itertools
import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .engines import Engine, all_engines, check_engine_name, get_engine
from .errors import InputError
from .profile import Config

#: A sweep of more values than this is refused (each value is a run on every engine).
MAX_SWEEP_VALUES = 10_000


def variants_factory(sets: dict[str, str], sweeps: list[tuple[str, list[str]]]):
    """case -> its variants: the --set values, crossed with every combination of the sweeps."""
    def variants(case) -> list[dict[str, Any]]:
        if not sweeps:
            return [dict(sets)]
        names = [n for n, _ in sweeps]
        out = []
        for combo in itertools.product(*(vals for _, vals in sweeps)):
            v = dict(sets)
            v.update(zip(names, combo, strict=True))
            out.append(v)
        return out
    return variants


def select_engines(names: Sequence[str] | None, config: Config) -> list[Engine]:
    """The engines named (each once, each available), or every available one; a configured
    executable or alias that cannot run here is bad input, never silently left out."""
    if names:
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise InputError("--engine", twice[0], "each engine once")
        engines = []
        for name in names:
            engine = get_engine(check_engine_name(name, config), config)
            if not engine.available():
                refuse_configured(engine)
                raise InputError("--engine", name, "an available engine (see workbench doctor)",
                                 engine.availability().reason)
            engines.append(engine)
        return engines
    engines = []
    for engine in all_engines(config):
        if engine.available():
            engines.append(engine)
        else:
            refuse_configured(engine)
    return engines


def refuse_configured(engine) -> None:
    """A configuration file that names an executable that cannot be used, or an alias that
    cannot run here, is bad input (exit 2, naming the file, the key and the value), not an
    engine silently left out: the user asked for it by writing it down."""
    if engine.profile.executable:
        raise InputError(f"{engine.profile.source}: [engines.{engine.name}] executable",
                         engine.profile.executable,
                         "the path of an executable file that runs the engine",
                         engine.availability().reason)
    if engine.name != engine.adapter:
        raise InputError(f"{engine.profile.source}: [engines.{engine.name}] adapter",
                         engine.adapter, f"an adapter that can run here (or an executable "
                         f"key for this alias's build of {engine.adapter})",
                         engine.availability().reason)


def positive_int(option: str, value, *, allow_none: bool = True) -> int | None:
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise InputError(option, value, "an integer >= 1")
    return value


def output_dir(text: str | None) -> Path:
    """The --out folder: it must be a writable folder or creatable as one (and its ``runs``
    a folder); nothing is created here, so bad input writes nothing."""
    out = Path(text or f"results/run-{time.strftime('%Y%m%d-%H%M%S')}")
    shown = str(out)
    try:
        if out.exists() and not out.is_dir():
            raise InputError("--out", shown, "a folder (this is an existing file)")
        if (out / "runs").exists() and not (out / "runs").is_dir():
            raise InputError("--out", shown, "a results folder whose runs/ is a folder (here "
                             "runs is a file)")
        probe = out
        while not probe.exists():
            probe = probe.parent
        if not probe.is_dir() or not os.access(probe, os.W_OK | os.X_OK):
            raise InputError("--out", shown, "a folder this user can write (or create)",
                             f"{probe} is not writable")
        if probe.resolve().parts[:2] in (("/", "proc"), ("/", "sys")):
            raise InputError("--out", shown, "a folder outside /proc and /sys")
    except InputError:
        raise
    except (OSError, ValueError) as exc:
        raise InputError("--out", shown, "a usable folder path", str(exc)) from exc
    return out
