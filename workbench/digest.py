"""Content digests of engine binaries and sources, for the run key (what build produced a run).

A run is reused only if its key matches, and the key covers the engine build itself: the path
and SHA-256 of the executable and of the libraries an adapter names (LIGGGHTS' libliggghts, the
wheel's liblammps, YADE's DEM package, own_solver's sources). Hashing tens of megabytes on every
command would cost a fraction of a second, so digests are remembered in a small JSON file in the
user's cache folder, keyed by path, size, modification time and inode: a file that changes gets
hashed again.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import tempfile
import threading
from collections.abc import Iterable
from pathlib import Path

_LOCK = threading.Lock()
_MEMORY: dict[str, str] = {}


def cache_file() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "workbench" / "file-digests.json"


def _stamp(path: Path) -> str:
    st = path.stat()
    return f"{path}|{st.st_size}|{st.st_mtime_ns}|{st.st_ino}"


def _load() -> dict[str, str]:
    try:
        data = json.loads(cache_file().read_text())
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _save(data: dict[str, str]) -> None:
    path = cache_file()
    with contextlib.suppress(OSError):  # a read-only home only costs the re-hash
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".digests.", suffix=".tmp")
        with os.fdopen(fd, "w") as fh:
            json.dump(data, fh, sort_keys=True)
        os.replace(tmp, path)


def file_digest(path: str | os.PathLike) -> str:
    """SHA-256 of a file's content (``missing`` when it cannot be read)."""
    path = Path(path).resolve()
    try:
        stamp = _stamp(path)
    except OSError:
        return "missing"
    with _LOCK:
        if stamp in _MEMORY:
            return _MEMORY[stamp]
        stored = _load()
        if stamp in stored:
            _MEMORY[stamp] = stored[stamp]
            return stored[stamp]
        h = hashlib.sha256()
        try:
            with open(path, "rb") as fh:
                for block in iter(lambda: fh.read(1 << 20), b""):
                    h.update(block)
        except OSError:
            return "missing"
        digest = h.hexdigest()
        _MEMORY[stamp] = digest
        stored[stamp] = digest
        # keep only the entries of files that still exist with that stamp
        _save({k: v for k, v in stored.items() if _current(k)})
        return digest


def _current(stamp: str) -> bool:
    path = stamp.split("|", 1)[0]
    try:
        return _stamp(Path(path)) == stamp
    except OSError:
        return False


def files_identity(paths: Iterable[str | os.PathLike]) -> dict[str, str]:
    """{resolved path: SHA-256} of each existing file (missing ones say so)."""
    return {str(Path(p).resolve()): file_digest(p) for p in paths}


def tree_digest(root: str | os.PathLike, pattern: str = "*.py") -> str:
    """One SHA-256 over the relative paths and contents of the files under ``root`` that match
    ``pattern`` (sorted): the digest of a package's source."""
    root = Path(root)
    h = hashlib.sha256()
    for path in sorted(root.rglob(pattern)):
        if "__pycache__" in path.parts:
            continue
        h.update(path.relative_to(root).as_posix().encode() + b"\0")
        h.update(path.read_bytes() + b"\0")
    return h.hexdigest()
