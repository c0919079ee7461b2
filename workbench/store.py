"""The run store: one directory per run, keyed by a hash of everything that decides the result.

A run directory is named ``<case>-<engine>-<label>-<key12>`` under ``OUT/runs/``; the key is a
SHA-256 over the canonical scenario (exact floats), every rendered input file (so the template
text is covered), the engine name and version and the runner settings that can change the
numbers (MPI ranks, threads, launcher). A run counts as done only when its ``run.json`` says
so; ``run.json`` is written atomically (temporary file, then rename), so a crash never leaves a
run looking done. A run directory is claimed with an exclusive lock while it is being written,
so two runners pointed at the same ``OUT`` never write into one directory at the same time.

``results_index(DIR, ...)`` reads every finished ``run.json`` under one or more results
directories into one pandas DataFrame (one row per run, ``param.*`` and ``obs.*`` columns).
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import re
import socket
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from comparisons.files import atomic_write_json  # noqa: F401  (re-exported: the run store)

RUN_FILE = "run.json"
RUNS_DIR = "runs"
ATTEMPTS_DIR = "attempts"
LOCK_SUFFIX = ".lock"
LOCKS_DIR = ".locks"
#: Statuses of a finished run that a rerun reuses; anything else is redone.
REUSABLE_STATUSES = ("ok", "unstable")
STORE_SCHEMA_VERSION = 1


def run_key(scenario_json: str, files: dict[str, str], engine: str, version: str,
            settings: dict[str, Any]) -> str:
    """SHA-256 over the canonical scenario, each input file (name and text), engine, version
    and runner settings; each part is length-free but NUL-separated and in a fixed order."""
    h = hashlib.sha256()
    for part in (scenario_json, engine, version, json.dumps(settings, sort_keys=True)):
        h.update(part.encode())
        h.update(b"\0")
    for name in sorted(files):
        h.update(name.encode() + b"\0" + files[name].encode() + b"\0")
    return h.hexdigest()


def readable(text: str, limit: int = 60) -> str:
    slug = re.sub(r"[^A-Za-z0-9.=_-]+", "_", text).strip("_")
    return slug[:limit] or "default"


def run_dir_name(case: str, engine: str, variant: str, key: str) -> str:
    return f"{case}-{engine}-{readable(variant)}-{key[:12]}"


def read_run_file(run_dir: Path) -> dict[str, Any] | None:
    """The parsed ``run.json`` (done or not), or None when missing or unreadable."""
    try:
        data = json.loads((Path(run_dir) / RUN_FILE).read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def read_run(run_dir: Path) -> dict[str, Any] | None:
    """The run's record, or None when the run is not done (missing or unreadable run.json)."""
    data = read_run_file(run_dir)
    return data if data is not None and data.get("done") is True else None


@contextlib.contextmanager
def claim(run_dir: Path) -> Iterator[None]:
    """Hold an exclusive lock on ``run_dir`` (a ``<run_dir>.lock`` file beside it) while the
    run is checked, set aside and written. A second runner waits here, then finds the run
    done and reuses it. The lock is released by the kernel if the holder dies (kill -9).
    Lock files live in ``OUT/.locks/`` so that ``OUT/runs/`` holds run directories only."""
    run_dir = Path(run_dir)
    lock = run_dir.parent.parent / LOCKS_DIR / (run_dir.name + LOCK_SUFFIX)
    lock.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)


def host() -> str:
    return socket.gethostname()


# --- the results index -------------------------------------------------------------------------
INDEX_COLUMNS = ("case", "variant", "engine", "engine_version", "status", "reason", "wall_s",
                 "started", "ended", "exit_code", "mpi_ranks", "host", "key", "run_dir")


def iter_run_files(*dirs: str | os.PathLike) -> Iterator[Path]:
    """Every ``run.json`` under the given results directories (``OUT/runs/*/run.json``), run
    directories (``.../run.json``) or folders holding several results directories."""
    seen: set[Path] = set()
    for d in dirs:
        d = Path(d)
        if (d / RUN_FILE).is_file():
            candidates = [d / RUN_FILE]
        else:
            candidates = sorted(d.glob(f"**/{RUNS_DIR}/*/{RUN_FILE}"))
        for path in candidates:
            real = path.resolve()
            if real not in seen and ATTEMPTS_DIR not in real.parts:
                seen.add(real)
                yield path


def results_index(*dirs: str | os.PathLike, include_unfinished: bool = False):
    """One pandas DataFrame, one row per run found under ``dirs``: the record's fields
    (``INDEX_COLUMNS``), every parameter as ``param.<name>``, every observable as
    ``obs.<name>`` and every native parameter as ``native.<name>``. Unfinished runs
    (``done`` false: interrupted or crashed) are left out unless ``include_unfinished``."""
    import pandas as pd

    rows = []
    for path in iter_run_files(*dirs):
        data = read_run_file(path.parent)
        if data is None or (not data.get("done") and not include_unfinished):
            continue
        rec = data.get("record", {})
        row: dict[str, Any] = {c: rec.get(c) for c in INDEX_COLUMNS}
        row.update(done=bool(data.get("done")), host=data.get("host"),
                   key=data.get("key", rec.get("key")), run_dir=str(path.parent),
                   workbench_version=data.get("workbench_version"))
        for prefix, field in (("param", "params"), ("obs", "observables"),
                              ("native", "native_parameters")):
            for name, value in (rec.get(field) or {}).items():
                row[f"{prefix}.{name}"] = value
        rows.append(row)
    columns = list(INDEX_COLUMNS) + ["done", "workbench_version"]
    frame = pd.DataFrame(rows)
    for c in columns:
        if c not in frame:
            frame[c] = pd.Series(dtype=object)
    if not frame.empty:
        frame = frame.sort_values(["case", "variant", "engine", "run_dir"], kind="stable")
    return frame.reset_index(drop=True)
