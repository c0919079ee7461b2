"""Plan and execute runs: case variant x engine -> run directory -> observables -> checks.

Planning builds every scenario first, so bad input fails (exit 2) before anything runs. Each run
goes through the named stages prepare (version, support, render, key) -> run -> read -> sanity
-> observe -> check; a failed run keeps its evidence in its directory and never stops the rest
of the suite. Where the runs execute is the executor's business (``workbench.executors``: a
local pool, or SLURM through submitit); the run store contract is the same for both.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import platform
import shutil
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from own_solver import strict_json

from . import __version__
from .cases import get_case
from .engines import Engine, get_engine
from .engines.base import InputBundle, Support, output_tail, reset_interrupt
from .errors import EngineRunError, InputError, WorkbenchError
from .profile import Config
from .scenario import Scenario
from .store import (
    ATTEMPTS_DIR,
    REUSABLE_STATUSES,
    RUN_FILE,
    RUNS_DIR,
    STORE_SCHEMA_VERSION,
    atomic_write_json,
    claim,
    host,
    read_run,
    run_dir_name,
    run_key,
)
from .trajectory import Trajectory

SUMMARY_SCHEMA_VERSION = 1
#: Per-run timeout when neither --timeout nor the engine profile's timeout_s sets one: long
#: enough for the largest default-suite run (seconds here) by two orders of magnitude, short
#: enough that a hung engine does not hold a suite for the night.
DEFAULT_TIMEOUT_S = 900.0
FAILED_STATUSES = ("error", "timeout", "interrupted")


@dataclass(frozen=True)
class RunSpec:
    """One case variant on one engine, fully resolved and validated."""

    case: str
    variant: str
    params: dict[str, Any]
    engine: str
    scenario: Scenario
    expect_unstable: bool = False


@dataclass(frozen=True)
class RunSettings:
    """Runner settings that can change a run's numbers; they are part of the run key."""

    mpi_ranks: int = 1

    def __post_init__(self) -> None:
        if not isinstance(self.mpi_ranks, int) or isinstance(self.mpi_ranks, bool) \
                or self.mpi_ranks < 1:
            raise InputError("--mpi-ranks", self.mpi_ranks, "an integer >= 1")


@dataclass
class RunOutcome:
    record: dict[str, Any]
    checks: list[dict[str, Any]] = field(default_factory=list)
    reused: bool = False  # a finished run from the store, not executed now


@dataclass(frozen=True)
class Prepared:
    """A run after the pure stages: rendered, keyed, its directory known; ready to execute
    here or on a cluster node (it pickles)."""

    spec: RunSpec
    bundle: InputBundle
    key: str
    run_dir: Path
    base: dict[str, Any]
    timeout_s: float


def _jsonable(value: Any) -> Any:
    """A record as strict JSON (own_solver.strict_json): inf "inf", NaN null, paths text."""
    return strict_json.encode(value)


@dataclass(frozen=True)
class Variant:
    """One case variant, resolved, built and checked against dt_crit (no engine yet)."""

    case: str
    variant: str
    params: dict[str, Any]
    scenario: Scenario
    expect_unstable: bool


#: Planning many variants says how far it got every this many.
PLAN_PROGRESS_EVERY = 500


def plan_variants(case_names: Sequence[str], variants: Callable[[Any], list[dict[str, Any]]],
                  progress: Callable[[str], None] | None = None) -> list[Variant]:
    """Every variant of the cases, in the order requested, each built once; raises InputError
    on bad input, including two requested variants that are the same run (``0`` and ``-0``)."""
    out = []
    for name in case_names:
        case = get_case(name)
        requested = variants(case)
        seen: dict[str, dict[str, Any]] = {}
        for k, overrides in enumerate(requested):
            if progress and len(requested) > PLAN_PROGRESS_EVERY and k % PLAN_PROGRESS_EVERY == 0:
                progress(f"workbench: planning {case.name}: {k}/{len(requested)} variants")
            try:
                params = case.resolve(overrides)
                scenario, est = case.plan(params)
            except InputError:
                raise
            except (ArithmeticError, ValueError, RuntimeError) as exc:
                # a value inside a parameter's declared range that the case still cannot
                # compute with (an overflow): bad input naming what was set, not a traceback
                raise InputError(", ".join(sorted(overrides)) or "(defaults)",
                                 ", ".join(f"{k}={v}" for k, v in sorted(overrides.items())),
                                 f"values case {case.name} can compute a scenario from",
                                 f"{type(exc).__name__}: {exc}") from exc
            variant = case.variant(params)
            if variant in seen:
                raise InputError("--sweep/--set", f"{seen[variant]} and {overrides}",
                                 "distinct variants of a case",
                                 f"both are the variant {variant!r} of {case.name}")
            seen[variant] = overrides
            out.append(Variant(case.name, variant, params, scenario,
                               bool(scenario.force_dt and scenario.dt_s > est.dt_crit_s)))
    return out


def expand(variants: Sequence[Variant], engines: Sequence[Engine]) -> list[RunSpec]:
    """Every (variant, engine) pair, variants in order, engines in the order given."""
    return [RunSpec(v.case, v.variant, v.params, engine.name, v.scenario, v.expect_unstable)
            for v in variants for engine in engines]


def plan(case_names: Sequence[str], engines: Sequence[Engine],
         variants: Callable[[Any], list[dict[str, Any]]]) -> list[RunSpec]:
    """Every (variant, engine) pair, in the order requested; raises InputError on bad input."""
    return expand(plan_variants(case_names, variants), engines)


def mpi_capable(engine: Engine) -> bool:
    """LIGGGHTS and LAMMPS can run one scenario on several MPI ranks (``mpi_launcher``)."""
    return callable(getattr(engine, "mpi_launcher", None))


# --- progress ------------------------------------------------------------------------------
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


def _as_progress(progress: Progress | Callable[[str], None] | None) -> Progress:
    if isinstance(progress, Progress):
        return progress
    if progress is None:
        return Progress(write=lambda line: None)
    return Progress(write=progress)


# --- the runner ------------------------------------------------------------------------------
class Runner:
    def __init__(self, out_dir: Path, config: Config, *, jobs: int = 1,
                 timeout_s: float | None = None, force: bool = False,
                 settings: RunSettings | None = None, executor: Any = None,
                 progress: Progress | Callable[[str], None] | None = None) -> None:
        self.out_dir = Path(out_dir).resolve()
        self.config = config
        self.jobs = max(1, int(jobs))
        if timeout_s is not None and not (timeout_s > 0 and math.isfinite(timeout_s)):
            raise InputError("--timeout", timeout_s, "a positive finite number of seconds")
        self.timeout_s = timeout_s
        self.force = force
        self.settings = settings or RunSettings()
        self.executor = executor
        self.progress = _as_progress(progress)
        self._engines: dict[str, Engine] = {}
        self._lock = threading.Lock()

    def __getstate__(self) -> dict[str, Any]:  # shipped to a cluster node by submitit
        state = dict(self.__dict__)
        state.update(_engines={}, _lock=None, executor=None, progress=None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._lock = threading.Lock()
        self.progress = _as_progress(None)

    def engine(self, name: str) -> Engine:
        """The engine, its profile adjusted to the runner settings (the MPI launcher)."""
        with self._lock:
            if name not in self._engines:
                engine = get_engine(name, self.config)
                if self.settings.mpi_ranks > 1 and mpi_capable(engine):
                    engine.profile = dataclasses.replace(
                        engine.profile,
                        launcher=tuple(engine.mpi_launcher(self.settings.mpi_ranks)))
                self._engines[name] = engine
            return self._engines[name]

    def ranks_of(self, engine: Engine) -> int:
        return self.settings.mpi_ranks if mpi_capable(engine) else 1

    def key_settings(self, engine: Engine) -> dict[str, Any]:
        """What of the launch can change the numbers: MPI ranks (the domain decomposition and
        summation order), threads, the launcher. The timeout is not here: it decides only
        whether a run finishes, and a run that timed out is redone, never reused."""
        return {"mpi_ranks": self.ranks_of(engine), "threads": engine.profile.threads,
                "launcher": list(engine.profile.launcher), "env": dict(engine.profile.env),
                "build": engine.identity()}

    # --- prepare: the pure stages ---------------------------------------------------------
    def prepare(self, spec: RunSpec) -> Prepared | RunOutcome:
        """Version, native parameters, support, render, key and directory. Returns the
        finished outcome instead when the run cannot run (unsupported, render failed)."""
        case = get_case(spec.case)
        engine = self.engine(spec.engine)
        base = {"case": spec.case, "variant": spec.variant, "params": spec.params,
                "engine": spec.engine, "engine_version": None, "status": "error",
                "reason": "", "wall_s": None, "run_dir": None, "native_parameters": {},
                "observables": {}}
        try:
            version = engine.version()
        except WorkbenchError as exc:
            base.update(status="unsupported", reason=str(exc))
            return self._finish_unrun(case, spec, base)
        base["engine_version"] = version
        try:
            native = engine.native_parameters(spec.scenario)
        except Exception as exc:  # a translation bug must not take the suite down
            native = {"error": repr(exc)}
        base["native_parameters"] = native
        support = engine.supports(spec.scenario)
        if support.ok and engine.step_limit(spec.scenario):
            support = Support(False, engine.step_limit(spec.scenario))
        if not support.ok:
            base.update(status="unsupported", reason=support.reason)
            return self._finish_unrun(case, spec, base)
        try:
            bundle = engine.render(spec.scenario)
        except Exception as exc:  # a template that cannot express the scenario: evidence, go on
            base.update(status="error", reason=f"render failed: {type(exc).__name__}: {exc}")
            return self._finish_unrun(case, spec, base, verdict="error")
        timeout = self.timeout_s or engine.profile.timeout_s or DEFAULT_TIMEOUT_S
        settings = self.key_settings(engine)
        key = run_key(spec.scenario.canonical_json(), bundle.files, engine.name, version,
                      settings)
        run_dir = self.out_dir / RUNS_DIR / run_dir_name(spec.case, engine.name, spec.variant,
                                                         key)
        base.update(run_dir=str(run_dir), key=key, mpi_ranks=settings["mpi_ranks"],
                    threads=settings["threads"], timeout_s=timeout)
        return Prepared(spec, bundle, key, run_dir, base, timeout)

    def timeout_warnings(self, specs: Sequence[RunSpec]) -> list[str]:
        """One line per run expected to outlast its timeout at the engine's measured speed."""
        out = []
        for spec in specs:
            engine = self.engine(spec.engine)
            timeout = self.timeout_s or engine.profile.timeout_s or DEFAULT_TIMEOUT_S
            expected = engine.estimated_run_s(spec.scenario)
            if expected > timeout:
                out.append(f"{spec.case} {spec.variant} on {spec.engine}: "
                           f"{spec.scenario.n_steps} steps of {len(spec.scenario.spheres)} "
                           f"spheres should take about {expected:.3g} s here, beyond the "
                           f"timeout of {timeout:g} s (--timeout or timeout_s in the config)")
        return out

    def earlier_runs(self, specs: Sequence[RunSpec]) -> list[RunSpec]:
        """The runs of earlier commands recorded in this folder's summary.json that this
        command does not run again: planned anew from their parameters, so that run_all
        reuses and re-checks them (dropped when their case or parameters no longer plan)."""
        try:
            summary = load_summary(self.out_dir)
        except InputError:
            return []
        mine = {(s.case, s.variant, s.engine) for s in specs}
        known = {}
        for run in summary["runs"]:
            key = (run["case"], run["variant"], run["engine"])
            if key not in mine and key not in known and run.get("status") != "unsupported":
                known[key] = run
        out = []
        for (case, _, engine_name), run in known.items():
            params = run.get("params") or {}
            try:
                variants = plan_variants([case], lambda c, p=params: [p])
                engine = self.engine(engine_name)
            except (InputError, KeyError, TypeError, ValueError):
                continue
            if engine.available():
                out += expand(variants, [engine])
        return out

    def reusable(self, prep: Prepared) -> RunOutcome | None:
        """A finished run with the same key (ok or unstable), re-analysed: only the engine run
        is cached; its observables and checks are computed again from the stored tables with
        the current case, so a changed tolerance or reference changes the verdict (the summary
        holds the new analysis; the run's own run.json keeps the record of the run as it ran).
        None when there is nothing to reuse."""
        if self.force:
            return None
        done = read_run(prep.run_dir)
        if done is None or done.get("status") not in REUSABLE_STATUSES \
                or done.get("key") != prep.key:
            return None
        record = dict(done["record"])
        record.update({k: prep.base[k] for k in ("variant", "params", "native_parameters")})
        trajectory = None
        if record["status"] == "ok":
            try:
                trajectory = Trajectory.load(prep.run_dir)
            except (OSError, ValueError) as exc:  # tables gone or unreadable: run it again
                self.progress.message(f"workbench: {prep.run_dir.name}: stored tables "
                                      f"unreadable ({exc}); running it again")
                return None
        record, checks = self._analyse(prep.spec, record, trajectory)
        return RunOutcome(_jsonable(record), _jsonable(checks), reused=True)

    # --- execute: spawn, read, check --------------------------------------------------------
    def execute(self, spec: RunSpec) -> RunOutcome:
        prep = self.prepare(spec)
        if isinstance(prep, RunOutcome):
            return prep
        return self.execute_prepared(prep)

    def execute_prepared(self, prep: Prepared) -> RunOutcome:
        """Run one prepared run in its own directory, under the directory's lock (another
        runner on the same OUT may have finished it meanwhile: then it is reused)."""
        with claim(prep.run_dir):
            reused = self.reusable(prep)
            if reused is not None:
                return reused
            if prep.run_dir.exists():
                self._set_aside(prep.run_dir)
            prep.run_dir.mkdir(parents=True)
            return self._run(prep)

    def _run(self, prep: Prepared) -> RunOutcome:
        spec = prep.spec
        engine = self.engine(spec.engine)
        record = dict(prep.base)
        started = time.time()
        record.update(started=started, host=host(), pid=os.getpid())
        # a run.json that says "not done" from the first moment: a crash leaves it so
        self._write_record(prep, dict(record, status="running", reason="started"), [],
                           done=False)
        try:
            here = engine.version()
        except WorkbenchError as exc:  # on a cluster node the engine may be missing
            here = None
            record.update(status="error", reason=f"engine not usable on host {host()}: {exc}")
        trajectory = None
        if here is not None and here != prep.base["engine_version"]:
            record.update(status="error", reason=f"engine version here {here!r} differs "
                          f"from the planned {prep.base['engine_version']!r} (host {host()})")
        elif here is not None:
            trajectory = None
            try:
                run_record = engine.run(prep.bundle, prep.run_dir, prep.timeout_s)
                record["argv"] = run_record.argv
                record["exit_code"] = run_record.returncode
                trajectory = engine.read(prep.run_dir)
                trajectory.write(prep.run_dir)
                record["status"] = "ok"
            except EngineRunError as exc:
                # a parse or sanity error after the run keeps the run's argv and exit code
                record.update(status=exc.status, reason=str(exc).splitlines()[0],
                              argv=exc.argv or record.get("argv"),
                              exit_code=(exc.returncode if exc.returncode is not None
                                         else record.get("exit_code")),
                              evidence=(exc.stderr_tail
                                        or output_tail(prep.run_dir))[-4000:])
                trajectory = None
            except KeyboardInterrupt:
                record.update(status="interrupted", reason="interrupted by the user (Ctrl-C)",
                              ended=time.time())
                record["wall_s"] = record["ended"] - started
                self._write_record(prep, record, [], done=False)
                raise
            except Exception as exc:  # an adapter bug: keep the evidence, carry on
                record.update(status="error", reason=f"{type(exc).__name__}: {exc}")
                trajectory = None
        record["ended"] = time.time()
        record["wall_s"] = record["ended"] - started
        if record["status"] == "interrupted":
            self._write_record(prep, record, [], done=False)
            return RunOutcome(_jsonable(record), [])

        record, checks = self._analyse(spec, record, trajectory)
        record = _jsonable(record)
        checks = _jsonable(checks)
        self._write_record(prep, record, checks, done=True)
        return RunOutcome(record, checks)

    def _analyse(self, spec: RunSpec, record: dict, trajectory: Trajectory | None
                 ) -> tuple[dict, list[dict[str, Any]]]:
        """The observe and check stages: observables from the tables, checks against the
        case's references and tolerances (and the stability check of a variant above dt_crit);
        error rows for a run that gave no tables."""
        case = get_case(spec.case)
        record = dict(record)
        checks: list[dict[str, Any]] = []
        if trajectory is not None:
            try:
                observables = case.observe(trajectory, spec.scenario, spec.params)
                record["observables"] = observables
                checks = [c.to_dict() for c in
                          case.checks(spec.params, observables, spec.engine, spec.variant)]
            except Exception as exc:
                record.update(status="error",
                              reason=f"observables failed: {type(exc).__name__}: {exc}")
        checks += self._stability_checks(spec, record)
        if record["status"] in ("error", "timeout", "unstable") and not any(
                c["observable"] == "stability" for c in checks):
            checks = [self._error_check(spec, obs.name, record) for obs in case.observables]
        return record, checks

    def record_failure(self, prep: Prepared, status: str, reason: str, evidence: str = "",
                       *, done: bool = True) -> RunOutcome:
        """Record a run that failed outside the engine call (a cluster job that died without
        a result, an interruption before it started) in its own directory."""
        spec = prep.spec
        case = get_case(spec.case)
        record = dict(prep.base, status=status, reason=reason, evidence=evidence[-4000:],
                      ended=time.time())
        checks = [] if status == "interrupted" else (
            self._stability_checks(spec, record)
            or [self._error_check(spec, obs.name, record) for obs in case.observables])
        with claim(prep.run_dir):
            current = read_run(prep.run_dir)
            if current is not None and current.get("key") == prep.key:
                return RunOutcome(current["record"], current["checks"])  # it finished after all
            prep.run_dir.mkdir(parents=True, exist_ok=True)
            record, checks = _jsonable(record), _jsonable(checks)
            self._write_record(prep, record, checks, done=done and status != "interrupted")
        return RunOutcome(record, checks)

    def _stability_checks(self, spec: RunSpec, record: dict) -> list[dict[str, Any]]:
        """A variant run above the critical time step expects a detected blow-up."""
        if not spec.expect_unstable:
            return []
        unstable = record["status"] == "unstable"
        if unstable:
            record["status_expected"] = True
        return [{"case": spec.case, "variant": spec.variant, "engine": spec.engine,
                 "observable": "stability", "value": record["status"], "reference": "unstable",
                 "reference_kind": "theory", "abs_error": None, "rel_error": None,
                 "tolerance": None, "tolerance_kind": "abs",
                 "verdict": "pass" if unstable else "fail",
                 "reason": "" if unstable else
                 f"dt above the critical time step should blow up; run status was "
                 f"{record['status']}"}]

    @staticmethod
    def _error_check(spec: RunSpec, observable: str, record: dict) -> dict[str, Any]:
        return {"case": spec.case, "variant": spec.variant, "engine": spec.engine,
                "observable": observable, "value": None, "reference": None,
                "reference_kind": "theory", "abs_error": None, "rel_error": None,
                "tolerance": None, "tolerance_kind": "rel", "verdict": "error",
                "reason": f"run {record['status']}: {record['reason']}"}

    def _finish_unrun(self, case, spec: RunSpec, record: dict,
                      verdict: str = "unsupported") -> RunOutcome:
        checks = [{"case": spec.case, "variant": spec.variant, "engine": spec.engine,
                   "observable": obs.name, "value": None, "reference": None,
                   "reference_kind": "theory", "abs_error": None, "rel_error": None,
                   "tolerance": None, "tolerance_kind": "rel", "verdict": verdict,
                   "reason": record["reason"]} for obs in case.observables]
        return RunOutcome(_jsonable(record), _jsonable(checks))

    def _write_record(self, prep: Prepared, record: dict, checks: list, *, done: bool) -> None:
        atomic_write_json(prep.run_dir / RUN_FILE, _jsonable({
            "schema_version": STORE_SCHEMA_VERSION, "done": done, "status": record["status"],
            "key": prep.key, "record": record, "checks": checks, "argv": record.get("argv"),
            "exit_code": record.get("exit_code"), "started": record.get("started"),
            "ended": record.get("ended"), "host": host(),
            "versions": {"engine": record.get("engine_version"),
                         "workbench": __version__, "python": sys.version.split()[0]},
            "settings": {"mpi_ranks": record.get("mpi_ranks"),
                         "threads": record.get("threads"),
                         "timeout_s": record.get("timeout_s")},
            "python": sys.version.split()[0], "platform": platform.platform(),
            "workbench_version": __version__, "written": time.time()}))

    @staticmethod
    def _set_aside(run_dir: Path) -> None:
        """Keep the evidence of an earlier unfinished or failed attempt of the same run."""
        attempts = run_dir.parent.parent / ATTEMPTS_DIR
        attempts.mkdir(parents=True, exist_ok=True)
        target = attempts / f"{run_dir.name}-{time.strftime('%Y%m%dT%H%M%S')}"
        n = 0
        while target.exists():
            n += 1
            target = target.with_name(f"{run_dir.name}-{time.strftime('%Y%m%dT%H%M%S')}-{n}")
        shutil.move(str(run_dir), str(target))

    # --- a suite -----------------------------------------------------------------------------
    def run_all(self, specs: Sequence[RunSpec]) -> dict[str, Any]:
        """Run every spec (each distinct run once), in parallel on the executor; a summary
        in the order of ``specs``. On Ctrl-C the engines are killed, the running runs marked
        interrupted, and KeyboardInterrupt propagates with ``self.partial`` set."""
        from .executors import LocalExecutor

        reset_interrupt()
        executor = self.executor or LocalExecutor(self.jobs)
        outcomes: list[RunOutcome | None] = [None] * len(specs)
        todo: dict[Path, list[int]] = {}
        preps: dict[Path, Prepared] = {}
        self.progress.start(len(specs))

        def finish(i: int, outcome: RunOutcome, note: str = "") -> None:
            outcomes[i] = outcome
            status = outcome.record["status"]
            failed = status in FAILED_STATUSES or (
                status == "unstable" and not specs[i].expect_unstable)
            self.progress.finished(f"{specs[i].case} {specs[i].variant} {specs[i].engine}",
                                   status, failed, note)

        for i, spec in enumerate(specs):
            prep = self.prepare(spec)
            if isinstance(prep, RunOutcome):
                finish(i, prep)
                continue
            if prep.run_dir in todo:  # the same run asked for twice: one directory, one run
                todo[prep.run_dir].append(i)
                continue
            reused = self.reusable(prep)
            if reused is not None:
                finish(i, reused, " (reused)")
                continue
            todo[prep.run_dir] = [i]
            preps[prep.run_dir] = prep

        def on_start(prep: Prepared) -> None:
            self.progress.started()

        def on_done(prep: Prepared, outcome: RunOutcome) -> None:
            for i in todo[prep.run_dir]:
                finish(i, outcome, " (reused)" if outcome.reused else "")

        self.partial = None
        try:
            executor.run(self, list(preps.values()), on_start, on_done)
        except KeyboardInterrupt:
            self.partial = self._summary(outcomes)
            raise
        finally:
            self.progress.close()
        return self._summary(outcomes)

    @staticmethod
    def _summary(outcomes: Sequence[RunOutcome | None]) -> dict[str, Any]:
        return {"schema_version": SUMMARY_SCHEMA_VERSION,
                "runs": [o.record for o in outcomes if o is not None],
                "checks": [c for o in outcomes if o is not None for c in o.checks]}


def write_summary(out_dir: Path, summary: dict[str, Any]) -> Path:
    path = Path(out_dir) / "summary.json"
    atomic_write_json(path, summary)
    return path


def exit_status(summary: dict[str, Any], specs: Sequence[RunSpec]) -> int:
    """3 some run errored, timed out, was interrupted or went unstable unexpectedly;
    1 some check failed; 0 otherwise — over the runs of ``specs`` (the command just run; runs
    of earlier commands kept in the same folder are reported, not counted)."""
    mine = {(s.case, s.variant, s.engine) for s in specs}
    expected = {(s.case, s.variant, s.engine) for s in specs if s.expect_unstable}
    for run in summary["runs"]:
        key = (run["case"], run["variant"], run["engine"])
        if key not in mine:
            continue
        status = run["status"]
        if status in FAILED_STATUSES:
            return 3
        if status == "unstable" and key not in expected:
            return 3
    if any(c["verdict"] == "fail" and (c["case"], c["variant"], c["engine"]) in mine
           for c in summary["checks"]):
        return 1
    return 0


def load_summary(out_dir: Path) -> dict[str, Any]:
    """The summary.json of a results folder, checked for the fields the reports need."""
    path = Path(out_dir) / "summary.json"
    if not path.is_file():
        raise InputError("DIR", str(out_dir), "a results directory containing summary.json")
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise InputError(str(path), "(file)", "a complete summary.json (strict JSON)",
                         f"it cannot be read: {exc}; rerun the command that wrote it") from exc
    if not (isinstance(data, dict) and isinstance(data.get("runs"), list)
            and isinstance(data.get("checks"), list)
            and all(isinstance(r, dict) and {"case", "variant", "engine", "status"} <= set(r)
                    for r in data["runs"])
            and all(isinstance(c, dict) and {"case", "variant", "engine", "verdict"} <= set(c)
                    for c in data["checks"])):
        raise InputError(str(path), "(file)", "a summary.json with runs and checks lists "
                         "(schema_version 1)")
    return data
