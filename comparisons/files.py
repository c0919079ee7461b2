"""Writing result files: atomically, and readable like any file the user creates.

Every result file (run records, ``summary.json``, the reports) is written to a uniquely named
temporary file in the target folder and renamed over the target: a reader sees the old file or
the new one, never half of one, and two writers never share a temporary file. ``mkstemp``
creates that file with mode 0600; it is given the mode an ordinary ``open()`` would have
(0666 less the umask, 0644 usually) before the rename, so a web server, a colleague or a CI
artifact collector can read the reports.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any


def _umask() -> int:
    """The process umask, read without changing it where Linux shows it (/proc), else by the
    set-and-restore idiom (once, at import, before any thread writes files)."""
    with contextlib.suppress(OSError, ValueError):
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


FILE_MODE = 0o666 & ~_umask()


def atomic_write_text(path: str | os.PathLike, text: str, *, durable: bool = False) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename (mode :data:`FILE_MODE`);
    ``durable`` also fsyncs the file and its folder (run records survive a power cut)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            if durable:
                fh.flush()
                os.fsync(fh.fileno())
        os.chmod(tmp, FILE_MODE)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    if durable:
        with contextlib.suppress(OSError):  # make the rename itself durable
            dir_fd = os.open(path.parent, os.O_RDONLY)
            try:
                os.fsync(dir_fd)
            finally:
                os.close(dir_fd)


def atomic_write_json(path: str | os.PathLike, data: Any, *, durable: bool = True) -> None:
    """Strict JSON (no NaN/Infinity tokens), sorted keys, written atomically."""
    atomic_write_text(path, json.dumps(data, indent=1, sort_keys=True, allow_nan=False),
                      durable=durable)
