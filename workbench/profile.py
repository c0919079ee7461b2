"""How this machine launches each engine: configuration, not code (STYLE.md habit 2).

Defaults are detected; a TOML file overrides them::

    [engines.liggghts]
    executable = "/opt/liggghts/bin/lmp_auto"   # a user's own build
    launcher = ["mpirun", "-np", "2"]           # an MPI launcher prefix
    env = { OMP_NUM_THREADS = "1" }

The file is, first that exists: ``--config PATH`` on the command line, ``$WORKBENCH_CONFIG``,
``./workbench.toml``, ``~/.config/workbench/config.toml``.
"""

from __future__ import annotations

import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from .errors import ConfigError

ENGINE_KEYS = {"executable", "launcher", "env", "threads", "timeout_s"}


@dataclass(frozen=True)
class Profile:
    """Launch settings of one engine. ``executable`` None means: detect it."""

    engine: str
    executable: str | None = None
    launcher: tuple[str, ...] = ()
    env: tuple[tuple[str, str], ...] = ()
    threads: int = 1
    timeout_s: float | None = None
    source: str = "defaults"

    def environment(self, base: dict[str, str] | None = None) -> dict[str, str]:
        """The subprocess environment: threads pinned so concurrent runs do not oversubscribe."""
        env = dict(os.environ if base is None else base)
        n = str(self.threads)
        env.update(OMP_NUM_THREADS=n, OPENBLAS_NUM_THREADS=n, MKL_NUM_THREADS=n)
        env.update(dict(self.env))
        return env


@dataclass(frozen=True)
class Config:
    profiles: dict[str, Profile] = field(default_factory=dict)
    path: Path | None = None

    def profile(self, engine: str) -> Profile:
        return self.profiles.get(engine, Profile(engine))


def config_path(explicit: str | os.PathLike | None = None) -> Path | None:
    if explicit:
        path = Path(explicit)
        if not path.is_file():
            raise ConfigError("--config", str(path), "an existing TOML file")
        return path
    env = os.environ.get("WORKBENCH_CONFIG")
    if env:
        path = Path(env)
        if not path.is_file():
            raise ConfigError("WORKBENCH_CONFIG", env, "the path of an existing TOML file")
        return path
    for candidate in (Path("workbench.toml"), Path.home() / ".config/workbench/config.toml"):
        if candidate.is_file():
            return candidate
    return None


def load_config(explicit: str | os.PathLike | None = None, *,
                known_engines: tuple[str, ...] = ()) -> Config:
    path = config_path(explicit)
    if path is None:
        return Config()
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(path), "(file)", "valid TOML", str(exc)) from exc
    engines = data.get("engines", {})
    if not isinstance(engines, dict):
        raise ConfigError(f"{path}: engines", engines, "a table [engines.NAME]")
    profiles = {}
    for name, table in engines.items():
        where = f"{path}: [engines.{name}]"
        if known_engines and name not in known_engines:
            raise ConfigError(where, name, f"one of {', '.join(known_engines)}")
        if not isinstance(table, dict):
            raise ConfigError(where, table, "a table of settings")
        unknown = set(table) - ENGINE_KEYS
        if unknown:
            raise ConfigError(f"{where} key", sorted(unknown)[0],
                              f"one of {', '.join(sorted(ENGINE_KEYS))}")
        exe = table.get("executable")
        if exe is not None and not isinstance(exe, str):
            raise ConfigError(f"{where} executable", exe, "a path string")
        launcher = table.get("launcher", [])
        if isinstance(launcher, str) or not all(isinstance(a, str) for a in launcher):
            raise ConfigError(f"{where} launcher", launcher, "a list of strings")
        env = table.get("env", {})
        if not isinstance(env, dict) or not all(isinstance(v, str) for v in env.values()):
            raise ConfigError(f"{where} env", env, "a table of string values")
        threads = table.get("threads", 1)
        if not isinstance(threads, int) or threads < 1:
            raise ConfigError(f"{where} threads", threads, "an integer >= 1")
        timeout = table.get("timeout_s")
        if timeout is not None and (not isinstance(timeout, int | float) or timeout <= 0):
            raise ConfigError(f"{where} timeout_s", timeout, "a positive number of seconds")
        profiles[name] = Profile(engine=name, executable=exe, launcher=tuple(launcher),
                                 env=tuple(sorted(env.items())), threads=threads,
                                 timeout_s=timeout, source=str(path))
    return Config(profiles=profiles, path=path)
