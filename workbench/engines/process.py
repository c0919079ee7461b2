"""Engine processes: each run and probe in its own process group, killed as a whole on a
timeout or Ctrl-C, never through a shell (the only module that spawns anything).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import EngineInterrupted, EngineRunError, EngineTimeout

STDOUT_FILE = "stdout.txt"
STDERR_FILE = "stderr.txt"


@dataclass
class RunRecord:
    engine: str
    argv: list[str]
    returncode: int | None
    started: float
    ended: float
    workdir: Path
    status: str = "ok"
    reason: str = ""
    extra: dict = field(default_factory=dict)

    @property
    def wall_s(self) -> float:
        return self.ended - self.started

    def tail(self, n_lines: int = 25) -> str:
        return output_tail(self.workdir, n_lines)


def output_tail(workdir: Path, n_lines: int = 25) -> str:
    lines: list[str] = []
    for name in (STDOUT_FILE, STDERR_FILE):
        path = workdir / name
        if path.exists():
            text = path.read_text(errors="replace").splitlines()
            if text:
                lines.append(f"[{name}]")
                lines.extend(text[-n_lines:])
    return "\n".join(lines)


# --- live engine processes ---------------------------------------------------------------
# Every engine runs in its own process group (session), so neither a terminal's Ctrl-C nor a
# timeout reaches only part of it. The runner threads wait on these groups; on Ctrl-C the main
# thread calls ``interrupt_all()``, which marks the interruption and kills every live group, so
# each waiting thread returns at once and records its run as interrupted.
_LIVE: dict[int, subprocess.Popen] = {}
_LIVE_LOCK = threading.Lock()
_INTERRUPTED = threading.Event()


def interrupt_all() -> int:
    """Kill the process group of every engine still running; returns how many were killed.
    Runs started after this call are refused (``EngineInterrupted``) until ``reset_interrupt``."""
    _INTERRUPTED.set()
    with _LIVE_LOCK:
        procs = list(_LIVE.values())
    for proc in procs:
        _signal_group(proc.pid, signal.SIGKILL)
    return len(procs)


def reset_interrupt() -> None:
    _INTERRUPTED.clear()


def live_process_groups() -> list[int]:
    with _LIVE_LOCK:
        return sorted(_LIVE)


def _signal_group(pgid: int, sig: int) -> None:
    try:
        os.killpg(pgid, sig)
    except (ProcessLookupError, PermissionError):
        pass


def _die_with_parent() -> None:  # pragma: no cover - runs in the forked child
    """Linux: the engine gets SIGKILL when the thread that started it dies (the runner killed
    with kill -9), instead of running on as an orphan and writing into a set-aside directory."""
    if _PRCTL is not None:
        _PRCTL(1, signal.SIGKILL)  # PR_SET_PDEATHSIG


def _load_prctl():
    if not sys.platform.startswith("linux"):
        return None
    try:
        import ctypes

        return ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None


_PRCTL = _load_prctl()


def run_command(argv: Sequence[str], workdir: Path, *, env: dict[str, str], timeout_s: float,
                engine: str) -> RunRecord:
    """Run ``argv`` in ``workdir`` in its own process group; stdin is /dev/null.

    On timeout or Ctrl-C the whole process group is killed (an MPI launcher's children too);
    if the runner itself is killed, the engine is killed with it. Never uses a shell.
    Raises ``EngineTimeout`` after ``timeout_s`` and ``EngineInterrupted`` when the runner was
    interrupted (``interrupt_all``) before or while the engine ran.
    """
    argv = [str(a) for a in argv]
    workdir = Path(workdir)
    evidence = dict(engine=engine, run_dir=workdir, argv=argv)
    if _INTERRUPTED.is_set():
        raise EngineInterrupted("not started: the runner was interrupted", **evidence)
    started = time.time()
    with open(workdir / STDOUT_FILE, "wb") as out, open(workdir / STDERR_FILE, "wb") as err:
        try:
            proc = subprocess.Popen(argv, cwd=workdir, env=env, stdin=subprocess.DEVNULL,
                                    stdout=out, stderr=err, start_new_session=True,
                                    preexec_fn=_die_with_parent if _PRCTL else None)
        except OSError as exc:
            raise EngineRunError(f"could not start the engine: {exc}", **evidence) from exc
        with _LIVE_LOCK:
            _LIVE[proc.pid] = proc
        try:
            if _INTERRUPTED.is_set():  # interrupted between the check above and the start
                _signal_group(proc.pid, signal.SIGKILL)
            returncode = proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired as exc:
            _kill_group(proc)
            raise EngineTimeout(f"no result after {timeout_s:g} s; process group killed",
                                stderr_tail=output_tail(workdir), **evidence) from exc
        except BaseException:
            _kill_group(proc)
            raise
        finally:
            # the group may hold children that outlived the leader (a daemonised helper)
            _signal_group(proc.pid, signal.SIGKILL)
            with _LIVE_LOCK:
                _LIVE.pop(proc.pid, None)
    ended = time.time()
    if _INTERRUPTED.is_set():
        raise EngineInterrupted(f"killed by the runner's interruption after "
                                f"{ended - started:.3g} s",
                                returncode=returncode, stderr_tail=output_tail(workdir),
                                **evidence)
    return RunRecord(engine=engine, argv=argv, returncode=returncode, started=started,
                     ended=ended, workdir=workdir)


def _kill_group(proc: subprocess.Popen) -> None:
    _signal_group(proc.pid, signal.SIGKILL)
    proc.wait()


@dataclass(frozen=True)
class ProbeResult:
    returncode: int
    stdout: str
    stderr: str


def probe(argv: Sequence[str], *, timeout_s: float = 60.0, env: dict[str, str] | None = None,
          cwd: str | os.PathLike | None = None) -> ProbeResult:
    """Run a short helper command (a version probe, ``ldd``) and return its output. Like an
    engine run it gets its own process group, stdin /dev/null and no shell; on timeout the
    whole group is killed (a probe that hangs leaves nothing behind) and
    ``subprocess.TimeoutExpired`` is raised."""
    with subprocess.Popen([str(a) for a in argv], cwd=cwd, env=env, stdin=subprocess.DEVNULL,
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          start_new_session=True) as proc:
        try:
            out, err = proc.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            _signal_group(proc.pid, signal.SIGKILL)
            proc.communicate()
            raise
        finally:
            _signal_group(proc.pid, signal.SIGKILL)  # helpers the probe left running
    return ProbeResult(proc.returncode, out.decode(errors="replace"),
                       err.decode(errors="replace"))
