"""The run store: one directory per run, keyed by a hash of everything that decides the result.

A run directory is named ``<case>-<engine>-<label>-<key>`` under ``OUT/runs/``; the key is a
SHA-256 over the canonical scenario (exact floats), every rendered input file (so the template
text is covered), the engine name and version and the runner settings. A run counts as done only
when its ``run.json`` says so; ``run.json`` is written atomically (temporary file, then rename),
so a crash never leaves a run looking done.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import socket
import tempfile
from pathlib import Path
from typing import Any

RUN_FILE = "run.json"
FINAL_STATUSES = ("ok", "unsupported", "unstable")


def run_key(scenario_json: str, files: dict[str, str], engine: str, version: str,
            settings: dict[str, Any]) -> str:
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


def atomic_write_json(path: Path, data: Any) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(data, fh, indent=1, sort_keys=True, allow_nan=False)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def read_run(run_dir: Path) -> dict[str, Any] | None:
    """The run's record, or None when the run is not done (missing or unreadable run.json)."""
    path = run_dir / RUN_FILE
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if data.get("done") else None


def host() -> str:
    return socket.gethostname()
