"""The workbench's exceptions: bad input before anything runs, engine failures with evidence."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path


class WorkbenchError(Exception):
    """Base class of every error the workbench raises on purpose."""


class InputError(WorkbenchError, ValueError):
    """Bad input: names the field, the value given and what is allowed (exit status 2)."""

    def __init__(self, field: str, value: object, allowed: str, hint: str = "") -> None:
        self.field, self.value, self.allowed, self.hint = field, value, allowed, hint
        msg = f"{field}: got {value!r}; allowed: {allowed}"
        if hint:
            msg += f" ({hint})"
        super().__init__(msg)


class ConfigError(InputError):
    """A bad configuration file entry (same quality of message as bad input)."""


class EngineUnavailable(WorkbenchError):
    """The engine cannot be used on this machine; the message says why and what to do."""


class EngineRunError(WorkbenchError):
    """An engine run failed. Carries the evidence: argv, exit code, run directory, stderr tail."""

    def __init__(self, message: str, *, engine: str = "", run_dir: Path | None = None,
                 argv: Sequence[str] = (), returncode: int | None = None,
                 stderr_tail: str = "", status: str = "error") -> None:
        self.engine, self.run_dir, self.argv = engine, run_dir, list(argv)
        self.returncode, self.stderr_tail, self.status = returncode, stderr_tail, status
        parts = [message]
        if engine:
            parts.append(f"engine={engine}")
        if run_dir is not None:
            parts.append(f"run_dir={run_dir}")
        if self.argv:
            parts.append("argv=" + " ".join(self.argv))
        if returncode is not None:
            parts.append(f"exit={returncode}")
        text = "; ".join(parts)
        if stderr_tail:
            text += "\n--- tail of the engine's output ---\n" + stderr_tail
        super().__init__(text)


class EngineTimeout(EngineRunError):
    def __init__(self, message: str, **kw) -> None:
        kw.setdefault("status", "timeout")
        super().__init__(message, **kw)


class ParseError(EngineRunError):
    """The engine finished but its output is missing, empty or unreadable."""


class UnstableRun(EngineRunError):
    """A numerical blow-up was detected: lost atoms, non-finite values or energy growth."""

    def __init__(self, message: str, **kw) -> None:
        kw.setdefault("status", "unstable")
        super().__init__(message, **kw)


class EngineInterrupted(EngineRunError):
    """The runner was interrupted (Ctrl-C, SIGTERM) and killed the engine's process group."""

    def __init__(self, message: str, **kw) -> None:
        kw.setdefault("status", "interrupted")
        super().__init__(message, **kw)
