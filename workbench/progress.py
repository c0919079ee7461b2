"""Progress of a suite: runs done / total and failures so far."""

from __future__ import annotations

import sys
import threading
from collections.abc import Callable
from typing import TextIO


class Progress:
    """Runs done / total and failures so far. On a terminal one line rewritten in place (with
    the runs in flight); otherwise one plain line per finished run, for logs and CI."""

    def __init__(self, stream: TextIO | None = None, *, tty: bool | None = None,
                 write: Callable[[str], None] | None = None) -> None:
        self.stream = stream if stream is not None else sys.stdout
        self.tty = bool(tty if tty is not None else
                        (write is None and hasattr(self.stream, "isatty")
                         and self.stream.isatty()))
        self._write = write
        self.total = self.done = self.failed = self.running = 0
        self._lock = threading.Lock()
        self._last_width = 0

    def _emit(self, line: str) -> None:
        if self._write is not None:
            self._write(line)
            return
        if self.tty:
            pad = max(0, self._last_width - len(line))
            self.stream.write("\r" + line + " " * pad)
            self._last_width = len(line)
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def _status_line(self, last: str = "") -> str:
        failed = f", {self.failed} failed" if self.failed else ""
        running = f", {self.running} running" if self.running else ""
        return f"[{self.done}/{self.total}] runs done{failed}{running}" + (
            f"  last: {last}" if last else "")

    def start(self, total: int) -> None:
        with self._lock:
            self.total, self.done, self.failed, self.running = total, 0, 0, 0
            if self.tty:
                self._emit(self._status_line())

    def started(self) -> None:
        with self._lock:
            self.running += 1

    def finished(self, label: str, status: str, failed: bool, note: str = "") -> None:
        with self._lock:
            self.done += 1
            self.running = max(0, self.running - 1)
            self.failed += bool(failed)
            if self.tty:
                self._emit(self._status_line(f"{label}: {status}"))
            else:
                so_far = f" ({self.failed} failed so far)" if self.failed else ""
                self._emit(f"[{self.done}/{self.total}] {label}: {status}{note}{so_far}")

    def message(self, text: str) -> None:
        with self._lock:
            if self.tty:
                self.stream.write("\r" + " " * self._last_width + "\r" + text + "\n")
                self.stream.flush()
                self._emit(self._status_line())
            else:
                self._emit(text)

    def close(self) -> None:
        with self._lock:
            if self.tty and self._write is None:
                self.stream.write("\n")
                self.stream.flush()


def as_progress(progress: Progress | Callable[[str], None] | None) -> Progress:
    if isinstance(progress, Progress):
        return progress
    if progress is None:
        return Progress(write=lambda line: None)
    return Progress(write=progress)
