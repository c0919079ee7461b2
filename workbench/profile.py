"""How this machine launches each engine: configuration, not code (what differs between machines is
configuration).

Defaults are detected; a TOML file overrides them::

    [engines.liggghts]
    executable = "/opt/liggghts/bin/lmp_auto"   # a user's own build
    launcher = ["mpirun", "-np", "2"]           # an MPI launcher prefix
    env = { OMP_NUM_THREADS = "1" }

The file is, first that exists: ``--config PATH`` on the command line, ``$WORKBENCH_CONFIG``,
``./workbench.toml``, ``~/.config/workbench/config.toml``.
"""

from __future__ import annotations

import difflib
import math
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


def _is_file(path: Path) -> bool:
    try:
        return path.is_file()
    except (OSError, ValueError):  # a NUL in the name, a path too long
        return False


def config_path(explicit: str | os.PathLike | None = None) -> Path | None:
    if explicit:
        path = Path(explicit)
        if not _is_file(path):
            raise ConfigError("--config", str(path), "an existing TOML file")
        return path
    env = os.environ.get("WORKBENCH_CONFIG")
    if env:
        path = Path(env)
        if not _is_file(path):
            raise ConfigError("WORKBENCH_CONFIG", env, "the path of an existing TOML file")
        return path
    for candidate in (Path("workbench.toml"), Path.home() / ".config/workbench/config.toml"):
        if _is_file(candidate):
            return candidate
    return None


def load_config(explicit: str | os.PathLike | None = None, *,
                known_engines: tuple[str, ...] = ()) -> Config:
    path = config_path(explicit)
    if path is None:
        return Config()
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(str(path), "(file)", "valid TOML", str(exc)) from exc
    except OSError as exc:
        raise ConfigError(str(path), "(file)", "a readable TOML file", str(exc)) from exc
    unknown_tables = sorted(set(data) - {"engines"})
    if unknown_tables:
        close = difflib.get_close_matches(unknown_tables[0], ["engines"], n=1)
        raise ConfigError(f"{path}: [{unknown_tables[0]}]", unknown_tables[0],
                          "the table [engines.NAME], the only top-level table",
                          f"did you mean [{close[0]}]?" if close else "")
    engines = data.get("engines", {})
    if not isinstance(engines, dict):
        raise ConfigError(f"{path}: engines", engines, "a table [engines.NAME]")
    profiles = {}
    for name, table in engines.items():
        where = f"{path}: [engines.{name}]"
        if known_engines and name not in known_engines:
            close = difflib.get_close_matches(name, known_engines, n=1)
            raise ConfigError(where, name, f"one of {', '.join(known_engines)}",
                              f"did you mean [engines.{close[0]}]?" if close else "")
        if not isinstance(table, dict):
            raise ConfigError(where, table, "a table of settings")
        unknown = set(table) - ENGINE_KEYS
        if unknown:
            raise ConfigError(f"{where} key", sorted(unknown)[0],
                              f"one of {', '.join(sorted(ENGINE_KEYS))}")
        exe = table.get("executable")
        if exe is not None and not _text(exe):
            raise ConfigError(f"{where} executable", exe, "a non-empty path string")
        launcher = table.get("launcher", [])
        if not isinstance(launcher, list) or not all(_text(a) for a in launcher):
            raise ConfigError(f"{where} launcher", launcher, "a list of non-empty strings")
        env = table.get("env", {})
        if not isinstance(env, dict) or not all(
                _text(k) and "=" not in k and isinstance(v, str) and "\0" not in v
                for k, v in env.items()):
            raise ConfigError(f"{where} env", env, "a table of NAME = \"value\" strings (no "
                              "'=' in a name, no NUL character)")
        threads = table.get("threads", 1)
        if isinstance(threads, bool) or not isinstance(threads, int) or not 1 <= threads <= 4096:
            raise ConfigError(f"{where} threads", threads, "an integer in [1, 4096]")
        timeout = table.get("timeout_s")
        if timeout is not None and (isinstance(timeout, bool)
                                    or not isinstance(timeout, int | float)
                                    or not math.isfinite(timeout) or timeout <= 0):
            raise ConfigError(f"{where} timeout_s", timeout,
                              "a positive finite number of seconds")
        profiles[name] = Profile(engine=name, executable=exe, launcher=tuple(launcher),
                                 env=tuple(sorted(env.items())), threads=threads,
                                 timeout_s=None if timeout is None else float(timeout),
                                 source=str(path))
    return Config(profiles=profiles, path=path)


def _text(value) -> bool:
    """A non-empty string without NUL (which no path, argument or variable may hold)."""
    return isinstance(value, str) and bool(value.strip()) and "\0" not in value
