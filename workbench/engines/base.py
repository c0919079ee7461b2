"""The shape of every engine adapter: plan → render → run → read.

An adapter is one module in this package with a subclass of :class:`Engine`, a templates folder
(``templates/<name>/``) and its tests. Its steps:

* ``plan(scenario) -> Plan`` — the translation: every number the engine will be given, in SI,
  in a frozen :class:`Plan` (the adapter's subclass), with the native parameters it reports;
  raises :class:`Unsupported` with the reason when the engine cannot run the scenario as
  written. Pure: no process is started.
* ``supports(scenario)`` tries ``plan`` (and the installed build's packages, probed once).
* ``render(scenario)`` fills the templates from the plan alone (``render_plan``): pure, so the
  rendered text is what the run key hashes.
* ``run(bundle, workdir)`` — the only step that starts a process (:mod:`.process`), with the
  engine's :class:`Launch` (executable, launcher, environment, threads).
* ``read(workdir) -> Trajectory`` — the standard tables. The runner's *sanity* stage
  (:func:`.sanity.check_trajectory`) follows, the same for every engine.

What an adapter declares as data: ``style`` (its line in the report's plots), ``models``
(where engines' models differ, e.g. how a bond fails: a case compares against theory only
engines whose model the theory describes), ``speed`` (for timeout warnings), ``max_steps``, and
``stepping_time(workdir)`` (what ``workbench bench`` reads back).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from own_solver.tangential import DEFAULT_RULE, TangentialRule, rule_parameters

from ..digest import files_identity
from ..equivalents import NOT_STATED, Contact, Equivalents
from ..errors import EngineRunError, EngineUnavailable, ParseError
from ..profile import Profile
from ..scenario import PeriodicCell, Scenario
from ..trajectory import Trajectory
from .process import STDERR_FILE, STDOUT_FILE, RunRecord, run_command

SCENARIO_FILE = "scenario.json"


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


class Unsupported(Exception):
    """The engine cannot run the scenario as written; the message says why."""

    @property
    def reason(self) -> str:
        return str(self)


@dataclass(frozen=True)
class Plan:
    """What an adapter will give its engine. Adapters subclass it with their fields (SI
    numbers, never formatted text); ``native`` is what ``native_parameters`` reports, so what
    is reported is what is rendered."""

    scenario: Scenario
    native: Mapping[str, float | str]


@dataclass(frozen=True)
class ModelChoice:
    """One of an engine's model choices where engines differ (``Engine.models``): a name a case
    can test (e.g. ``bond_failure`` = ``potyondy_cundall``) and what it means for that engine."""

    name: str
    description: str


@dataclass(frozen=True)
class Launch:
    """How the engine process starts: launcher words before the command (an MPI launcher, a
    user's wrapper), the environment (library paths, thread pinning), the threads it may use."""

    launcher: tuple[str, ...]
    env: Mapping[str, str]
    threads: int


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


class Engine:
    """Base of the adapters. Subclasses set ``name``, ``executable_names`` and implement
    ``_detect_version``, ``plan``, ``render_plan``, ``command`` and ``read``; they may extend
    ``check_output``, ``capabilities``, ``launch`` and ``stepping_time``."""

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
    #: (colour, line style) of this engine's curves in the report
    style: tuple[str, str] = ("tab:gray", "-")
    #: The engine's model where engines differ (key -> choice), see :class:`ModelChoice`.
    models: Mapping[str, ModelChoice] = {}
    #: The engine can run one scenario on several MPI ranks (``mpi_launcher``).
    mpi: bool = False
    #: How the engine keeps its tangential spring (own_solver emulates it on request:
    #: ``tangential_rule=NAME``), and where its code fixes that (the reason of an unsupported
    #: history; docs/engines.md#tangential-rules).
    tangential_rule: TangentialRule = DEFAULT_RULE
    tangential_source: str = ""
    #: the name as the engine's users write it (LIGGGHTS)
    display_name: str = ""
    #: The adapter renders a periodic cell with its stress servo (Scenario.periodic,
    #: docs/contracts.md#periodic-cell) and writes the cell table; an adapter that does not is
    #: unsupported for such scenarios, with the reason (:meth:`supports`).
    periodic_cell: bool = False

    def __init__(self, profile: Profile | None = None) -> None:
        self.profile = profile or Profile(self.name)
        # the profile names the instance: a configured alias runs this adapter as itself
        self.name = self.profile.engine or self.name
        self._availability: Availability | None = None

    @property
    def adapter(self) -> str:
        """The built-in engine this is (the class's ``name``), whatever the instance is called:
        what code that depends on the kind of engine reads, since ``name`` may be an alias."""
        return type(self).name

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
        """What ``workbench doctor`` lists: features, and each declared model as key:name."""
        return [f"{key}:{choice.name}" for key, choice in self.models.items()]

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

    # --- plan and render (pure) --------------------------------------------------------------
    def plan(self, scenario: Scenario) -> Plan:
        """The translation of ``scenario`` for this engine; raises :class:`Unsupported`."""
        raise NotImplementedError

    def supports(self, scenario: Scenario) -> Support:
        """Yes, or the reason why not: a periodic cell the adapter does not render, the plan's
        (or the step limit's)."""
        if scenario.periodic is not None and not self.periodic_cell:
            return Support(False, f"{self.display_name or self.name}: no periodic cell "
                           "rendered yet (docs/contracts.md#periodic-cell)")
        try:
            self.plan(scenario)
        except Unsupported as exc:
            return Support(False, exc.reason)
        limit = self.step_limit(scenario)
        return Support(False, limit) if limit else SUPPORTED

    def render(self, scenario: Scenario) -> InputBundle:
        return self.render_plan(self.plan(scenario))

    def render_plan(self, plan: Plan) -> InputBundle:
        """The input files from the plan alone (pure)."""
        raise NotImplementedError

    def native_parameters(self, scenario: Scenario) -> dict[str, float | str]:
        """What the engine is given or computes, in its own terms (SI): the plan's."""
        return dict(self.plan(scenario).native)

    def contact_equivalents(self, plan: Plan, contact: Contact) -> Equivalents:
        """E*, G*, R*, m*, the normal stiffness, c_n and ζ that the engine's own documented rules
        make of the numbers ``plan`` gives it for one contact, with the damping input handed
        over and one sentence per rule (:mod:`workbench.equivalents`, ``workbench explain``):
        read from the plan's fields, never re-planned, so what is explained is what is
        rendered. Default: not stated."""
        return NOT_STATED

    # --- run ---------------------------------------------------------------------------------
    def launch(self) -> Launch:
        """The profile's launcher, environment and threads (adapters add library paths)."""
        return Launch(tuple(self.profile.launcher), self.profile.environment(),
                      self.profile.threads)

    def mpi_launcher(self, n_ranks: int) -> list[str]:
        raise NotImplementedError(f"{self.name} does not run under MPI")

    def command(self, bundle: InputBundle, workdir: Path) -> list[str]:
        raise NotImplementedError

    def run(self, bundle: InputBundle, workdir: Path, timeout_s: float | None = None
            ) -> RunRecord:
        """Write the bundle, run the engine, apply the checks of its output that need no
        parsing (exit status, error markers)."""
        workdir = Path(workdir)
        bundle.write(workdir)
        timeout = timeout_s or self.profile.timeout_s or self.default_timeout_s
        launch = self.launch()
        argv = list(launch.launcher) + self.command(bundle, workdir)
        record = run_command(argv, workdir, env=dict(launch.env), timeout_s=timeout,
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

    # --- read --------------------------------------------------------------------------------
    def read(self, workdir: Path) -> Trajectory:
        raise NotImplementedError

    def stepping_time(self, workdir: Path) -> tuple[float | None, str]:
        """(seconds spent stepping, how it was measured) of a finished run, for ``workbench
        bench``; None when the engine's output does not say."""
        return None, "not reported"

    @staticmethod
    def scenario_of(workdir: Path) -> Scenario:
        """The scenario a run was rendered from (every bundle carries ``scenario.json``)."""
        path = Path(workdir) / SCENARIO_FILE
        if not path.exists():
            raise ParseError(f"{SCENARIO_FILE} missing from the run directory", run_dir=workdir)
        return Scenario.from_json(path.read_text())


def history_of(rule: TangentialRule, history: str, label: str, source: str) -> str:
    """``history`` with ``native`` resolved by the rule, or :class:`Unsupported` if the code
    whose rule it is (``label``; ``source``: where it fixes that) lacks it."""
    resolved = rule.native_history if history == "native" else history
    if resolved not in rule.histories:
        raise Unsupported(f"tangential_history={resolved}: {label} keeps the tangential spring "
                          f"only as {' or '.join(rule.histories)} ({source})")
    return resolved


def engine_tangential_history(scenario: Scenario, engine: type[Engine]) -> str:
    """The tangential history ``engine`` runs for the scenario (``native``: its own), or
    :class:`Unsupported` with the reason: another engine's rule (only own_solver emulates
    those) or a history the engine's code lacks (docs/engines.md#tangential-rules)."""
    law = scenario.contact
    if law.tangential_rule not in ("native", engine.name):
        raise Unsupported(f"tangential_rule={law.tangential_rule}: {engine.display_name} runs "
                          "its own tangential rule; only own_solver emulates another engine's")
    return history_of(engine.tangential_rule, law.tangential_history, engine.display_name,
                      engine.tangential_source)


def tangential_native(scenario: Scenario, engine: type[Engine]) -> dict[str, str]:
    """The native parameters that name the tangential rule ``engine`` runs the scenario with
    (own_solver.tangential.RULE_PARAMETERS): its history, cap, frame, levers and limit."""
    return rule_parameters(engine.tangential_rule, engine_tangential_history(scenario, engine))


def scenario_file(scenario: Scenario) -> dict[str, str]:
    """Every bundle carries its scenario, so ``read(workdir)`` needs nothing else."""
    return {SCENARIO_FILE: json.dumps(scenario.to_dict(), sort_keys=True, indent=1)}


def periodic_native(cell: PeriodicCell) -> dict[str, float]:
    """The native parameters every adapter reports for a periodic cell the same way: its initial
    lengths and its servo's target, gain and largest rate (an adapter adds how its engine
    measures and deforms, in its own terms)."""
    out = {f"periodic.lengths_m[{axis}]": length
           for axis, length in zip("xyz", cell.lengths_m, strict=True)}
    out.update({"periodic.servo.target_mean_stress_Pa": cell.target_mean_stress_Pa,
                "periodic.servo.gain_1_s": cell.servo_gain_1_s,
                "periodic.servo.max_strain_rate_1_s": cell.max_strain_rate_1_s})
    return out


def describe(engine: Engine) -> dict[str, Any]:
    """What the results carry about an engine (summary.json ``engines``): its version, adapter,
    report style and declared models. An alias keeps its adapter's colour with a dotted line,
    so two builds of one engine stay apart in the plots."""
    av = engine.availability()
    linestyle = engine.style[1] if engine.name == engine.adapter else ":"
    return {"name": engine.name, "adapter": engine.adapter,
            "version": av.version if av.available else None,
            "style": {"color": engine.style[0], "linestyle": linestyle},
            "models": {key: {"name": c.name, "description": c.description}
                       for key, c in engine.models.items()}}
