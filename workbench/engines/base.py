"""What every engine adapter is made of: render (pure), run (the only step that spawns a
process), read (the standard tables), plus availability, support and native parameters.

An adapter is a small subclass of :class:`Engine` in its own module. The base class holds only
the mechanics that are the same for every engine: writing the bundle, launching the command
with its process group, the exit-status and error-marker sanity checks, and finite-value checks.
"""

from __future__ import annotations

import importlib.resources
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import jinja2
import numpy as np
import pandas as pd

from ..digest import files_identity
from ..errors import (
    EngineInterrupted,
    EngineRunError,
    EngineTimeout,
    EngineUnavailable,
    ParseError,
    UnstableRun,
)
from ..profile import Profile
from ..scenario import Scenario
from ..trajectory import Trajectory

SCENARIO_FILE = "scenario.json"
STDOUT_FILE = "stdout.txt"
STDERR_FILE = "stderr.txt"


@dataclass(frozen=True)
class Availability:
    available: bool
    version: str | None = None
    reason: str = ""
    executable: str | None = None


@dataclass(frozen=True)
class Support:
    ok: bool
    reason: str = ""

    def __bool__(self) -> bool:
        return self.ok


SUPPORTED = Support(True)


@dataclass(frozen=True)
class InputBundle:
    """The rendered input: file name -> text, and which file the engine is started on."""

    engine: str
    files: dict[str, str]
    entry: str

    def write(self, workdir: Path) -> None:
        workdir.mkdir(parents=True, exist_ok=True)
        for name, text in self.files.items():
            (workdir / name).write_text(text)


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


class Engine:
    """Base of the four adapters. Subclasses set ``name``, ``executable_names`` and implement
    ``_detect_version``, ``capabilities``, ``supports``, ``render``, ``command``, ``read``,
    ``native_parameters``; they may extend ``check_output``.
    """

    name: str = ""
    executable_names: tuple[str, ...] = ()
    install_hint: str = ""
    #: Lines in the engine's output that mean failure even with exit status 0.
    error_markers: tuple[str, ...] = (r"^ERROR", r"^Traceback \(most recent call last\)")
    default_timeout_s: float = 600.0
    #: A version probe that has not answered after this long is killed (with its children).
    probe_timeout_s: float = 60.0
    #: The most time steps the engine runs in one run (LIGGGHTS and LAMMPS refuse "run N"
    #: beyond a 32-bit integer); None: no limit below the workbench's own.
    max_steps: int | None = None
    #: Measured speed of this machine's engine (see ``estimated_run_s``): start-up seconds,
    #: seconds per step for a handful of spheres, and particle-steps per second in a bed.
    speed: tuple[float, float, float] = (1.0, 1e-5, 1e6)

    def __init__(self, profile: Profile | None = None) -> None:
        self.profile = profile or Profile(self.name)
        self._availability: Availability | None = None

    # --- detection -----------------------------------------------------------------------
    def executable(self) -> str | None:
        """The engine's executable: the configured path, else the first found on PATH."""
        if self.profile.executable:
            return self.profile.executable
        for name in self.executable_names:
            found = shutil.which(name)
            if found:
                return found
        return None

    def availability(self) -> Availability:
        if self._availability is None:
            self._availability = self._probe()
        return self._availability

    def _probe(self) -> Availability:
        exe = self.executable()
        if exe is None:
            return Availability(False, reason=f"{' or '.join(self.executable_names)} not found "
                                f"on PATH; {self.install_hint}")
        if not (os.path.isfile(exe) and os.access(exe, os.X_OK)):
            origin = (f"configured in {self.profile.source}"
                      if self.profile.executable else "found on PATH")
            return Availability(False, reason=f"executable {exe} ({origin}) does not exist or "
                                "is not executable; fix the path or " + self.install_hint,
                                executable=exe)
        try:
            version = self._detect_version(exe)
        except (OSError, subprocess.SubprocessError, ValueError) as exc:
            return Availability(False, reason=f"{exe} did not report a version: {exc}",
                                executable=exe)
        return Availability(True, version=version, executable=exe)

    def available(self) -> bool:
        return self.availability().available

    def version(self) -> str:
        av = self.availability()
        if not av.available:
            raise EngineUnavailable(f"{self.name}: {av.reason}")
        return av.version or "unknown"

    def _detect_version(self, exe: str) -> str:
        raise NotImplementedError

    def capabilities(self) -> list[str]:
        return []

    def step_limit(self, scenario: Scenario) -> str:
        """Why the engine cannot run this many steps, or '' when it can."""
        if self.max_steps is not None and scenario.n_steps > self.max_steps:
            return (f"{self.name} runs at most {self.max_steps} steps in one run; this scenario "
                    f"needs {scenario.n_steps} ({scenario.duration_s:.6g} s at dt = "
                    f"{scenario.dt_s:.6g} s)")
        return ""

    def estimated_run_s(self, scenario: Scenario) -> float:
        """Wall time the run should take here: start-up + steps x (per-step overhead + spheres
        / particle-steps per second), from the engine's measured ``speed``."""
        startup, per_step, throughput = self.speed
        return startup + scenario.n_steps * (per_step + len(scenario.spheres) / throughput)

    # --- identity (part of the run key) ----------------------------------------------------
    def identity_files(self) -> list[Path]:
        """The files whose content decides what this engine computes: the executable, and the
        libraries an adapter adds (its main shared library)."""
        exe = self.executable()
        return [Path(exe)] if exe else []

    def identity(self) -> dict[str, str]:
        """{path: SHA-256} of :meth:`identity_files`: another build (a different binary, a
        patched library) gives another run key even with the same version string."""
        return files_identity(self.identity_files())

    # --- the three steps -----------------------------------------------------------------
    def supports(self, scenario: Scenario) -> Support:
        return SUPPORTED

    def render(self, scenario: Scenario) -> InputBundle:
        raise NotImplementedError

    def command(self, bundle: InputBundle, workdir: Path) -> list[str]:
        raise NotImplementedError

    def environment(self) -> dict[str, str]:
        return self.profile.environment()

    def run(self, bundle: InputBundle, workdir: Path, timeout_s: float | None = None
            ) -> RunRecord:
        """Write the bundle, run the engine, apply the sanity checks that need no parsing."""
        workdir = Path(workdir)
        bundle.write(workdir)
        timeout = timeout_s or self.profile.timeout_s or self.default_timeout_s
        argv = list(self.profile.launcher) + self.command(bundle, workdir)
        record = run_command(argv, workdir, env=self.environment(), timeout_s=timeout,
                             engine=self.name)
        self.check_output(record)
        return record

    def evidence(self, record: RunRecord) -> dict:
        """What an error about this run carries: engine, run directory, argv, exit code and
        the tail of the engine's output."""
        return dict(engine=self.name, run_dir=record.workdir, argv=record.argv,
                    returncode=record.returncode, stderr_tail=record.tail())

    def check_output(self, record: RunRecord) -> None:
        """Exit code 0 is necessary, not sufficient: scan the logs for error markers."""
        evidence = self.evidence(record)
        if record.returncode != 0:
            raise EngineRunError(f"engine exited with status {record.returncode}", **evidence)
        marker = self.find_marker(record.workdir, self.error_markers)
        if marker:
            raise EngineRunError(f"error marker in the engine output: {marker!r}", **evidence)

    @staticmethod
    def find_marker(workdir: Path, patterns: Sequence[str],
                    files: Sequence[str] = (STDOUT_FILE, STDERR_FILE)) -> str | None:
        regex = re.compile("|".join(f"(?:{p})" for p in patterns), re.MULTILINE)
        for name in files:
            path = workdir / name
            if path.exists():
                m = regex.search(path.read_text(errors="replace"))
                if m:
                    line_end = m.string.find("\n", m.start())
                    return m.string[m.start(): line_end if line_end >= 0 else None].strip()
        return None

    def read(self, workdir: Path) -> Trajectory:
        raise NotImplementedError

    def native_parameters(self, scenario: Scenario) -> dict[str, float | str]:
        raise NotImplementedError

    # --- shared helpers for read ---------------------------------------------------------
    @staticmethod
    def scenario_of(workdir: Path) -> Scenario:
        """The scenario a run was rendered from (every bundle carries ``scenario.json``)."""
        path = Path(workdir) / SCENARIO_FILE
        if not path.exists():
            raise ParseError(f"{SCENARIO_FILE} missing from the run directory", run_dir=workdir)
        return Scenario.from_json(path.read_text())

    def check_trajectory(self, traj: Trajectory, workdir: Path, scenario: Scenario) -> Trajectory:
        """Sanity after parsing: output present, all spheres present, finite numbers."""
        evidence = dict(engine=self.name, run_dir=workdir, stderr_tail=output_tail(workdir))
        if traj.particles.empty:
            raise ParseError("the engine wrote no particle output", **evidence)
        ids = set(traj.particles["id"].unique())
        expected = {s.id for s in scenario.spheres}
        if ids != expected:
            raise UnstableRun(f"spheres lost or unknown in the output: expected ids "
                              f"{sorted(expected)[:10]}, got {sorted(ids)[:10]}", **evidence)
        bad = traj.non_finite_columns()
        if bad:
            raise UnstableRun(f"non-finite values in {', '.join(bad)}", **evidence)
        n_out = traj.particles.groupby("id").size()
        if n_out.nunique() != 1:
            raise UnstableRun("spheres have different numbers of output rows "
                              "(atoms lost mid-run)", **evidence)
        # A sphere whose rows stop before the end was lost mid-run (also when it is the only
        # one): every engine writes a row at least every output_every steps up to the end.
        last = traj.particles.groupby("id")["t_s"].max()
        t_end = (scenario.n_steps - scenario.output_every) * scenario.dt_s
        short = last[last < t_end * (1.0 - 1e-9) - 1e-300]
        if len(short):
            raise UnstableRun(f"output of sphere(s) {list(short.index[:10])} stops at "
                              f"t = {short.min():.6g} s, before the end of the run "
                              f"({scenario.n_steps * scenario.dt_s:.6g} s): atoms lost",
                              **evidence)
        growth = energy_growth(traj, scenario)
        if growth:
            raise UnstableRun(growth, **evidence)
        return traj


def energy_growth(traj: Trajectory, scenario: Scenario, factor: float = 10.0) -> str:
    """Detect a numerical blow-up from the particle table alone (the same test for every engine).

    Passive contacts and bonds cannot create energy, so at every output time
    KE(t) <= KE(0) + PE(0) - PE(t) + W_loads(t) + E_elastic(0). The elastic energy at the start
    and the load work are not in the tables, so the budget adds a generous scale — each sphere
    lifted by its radius, each load's largest force over its sphere's displacement plus a
    radius — and a blow-up must exceed ``factor`` times that. An exploding explicit integrator
    exceeds it by orders of magnitude within a few steps; a correct run never comes near.
    Returns a description of the growth, or "" when there is none.
    """
    p = traj.particles.sort_values(["id", "t_s"])
    spheres = {s.id: s for s in scenario.spheres}
    ids = p["id"].to_numpy()
    mass = np.array([spheres[i].mass_kg for i in ids])
    inertia = np.array([spheres[i].inertia_kg_m2 for i in ids])
    radius = np.array([spheres[i].radius_m for i in ids])
    v2 = (p[["vx_m_s", "vy_m_s", "vz_m_s"]].to_numpy() ** 2).sum(axis=1)
    w2 = (p[["wx_rad_s", "wy_rad_s", "wz_rad_s"]].to_numpy() ** 2).sum(axis=1)
    x = p[["x_m", "y_m", "z_m"]].to_numpy()
    g = np.asarray(scenario.gravity_m_s2)
    frame = pd.DataFrame({
        "t_s": p["t_s"].to_numpy(),
        "ke": 0.5 * mass * v2 + 0.5 * inertia * w2,
        "pe": -mass * (x @ g),
        "scale": mass * np.linalg.norm(g) * radius,
    })
    for load in scenario.loads:
        sel = ids == load.sphere_id
        disp = np.linalg.norm(x[sel] - x[sel][0], axis=1) + radius[sel]
        f_max = np.maximum.accumulate(np.abs([load.magnitude_N(t) for t in frame["t_s"][sel]]))
        frame.loc[sel, "scale"] += f_max * disp
    per_t = frame.groupby("t_s").sum().sort_index()
    if per_t.empty:
        return ""
    ke, pe = per_t["ke"].to_numpy(), per_t["pe"].to_numpy()
    budget = ke[0] + np.maximum(pe[0] - pe, 0.0) + per_t["scale"].to_numpy()
    budget = np.maximum(budget, 1e-300)
    ratio = ke / budget
    k = int(np.argmax(ratio))
    if ratio[k] > factor:
        return (f"energy growth: kinetic energy {ke[k]:.6g} J at t = {per_t.index[k]:.6g} s "
                f"exceeds {factor:g} x the energy available ({budget[k]:.6g} J)")
    return ""


def scenario_file(scenario: Scenario) -> dict[str, str]:
    """Every bundle carries its scenario, so ``read(workdir)`` needs nothing else."""
    return {SCENARIO_FILE: json.dumps(scenario.to_dict(), sort_keys=True, indent=1)}


def template_folder(engine: str):
    """The engine's template folder: the package data ``workbench.templates/<engine>`` of an
    installed workbench, else the repository's ``templates/<engine>`` (a source checkout used
    with PYTHONPATH, where ``workbench.templates`` is not importable)."""
    try:
        folder = importlib.resources.files("workbench.templates") / engine
        if folder.is_dir():
            return folder
    except ModuleNotFoundError:
        pass
    return Path(__file__).resolve().parents[2] / "templates" / engine


def template_environment(engine: str, *, trim_blocks: bool = True) -> jinja2.Environment:
    """A strict jinja2 environment over the engine's templates: an undefined name is an error."""
    folder = template_folder(engine)

    def load(name: str):
        path = folder / name
        if not path.is_file():
            return None
        return path.read_text(encoding="utf-8"), str(path), lambda: True

    return jinja2.Environment(loader=jinja2.FunctionLoader(load),
                              undefined=jinja2.StrictUndefined, autoescape=False,
                              trim_blocks=trim_blocks, lstrip_blocks=trim_blocks,
                              keep_trailing_newline=True)
