"""Execute runs: case variant x engine -> run directory -> observables -> checks.

Each run goes through named stages: prepare (version, plan, support, render, key: pure) → run
(the engine process) → read (the adapter's tables) → sanity (:mod:`workbench.engines.sanity`,
the same for every engine) → observe and check (the case's). A failed run keeps its evidence in
its directory and never stops the rest of the suite. Planning is :mod:`workbench.planning`,
progress :mod:`workbench.progress`, the records and the summary :mod:`workbench.records`;
where the runs execute is the executor's business (:mod:`workbench.executors`: a local pool, or
SLURM through submitit); the run store contract is the same for both.
"""

from __future__ import annotations

import dataclasses
import math
import os
import shutil
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from . import records
from .cases import get_case
from .declarations import declarations
from .engines import Engine, get_engine
from .engines.base import describe
from .engines.process import output_tail, reset_interrupt
from .engines.sanity import check_trajectory
from .errors import EngineRunError, InputError, WorkbenchError
from .executors import LocalExecutor
from .planning import RunSettings, RunSpec, expand, mpi_capable, plan_variants
from .profile import Config
from .progress import Progress, as_progress
from .records import (
    FAILED_STATUSES,
    Prepared,
    RunOutcome,
    jsonable,
    load_summary,
    stability_checks,
    unrun_checks,
    write_record,
)
from .store import (
    ATTEMPTS_DIR,
    REUSABLE_STATUSES,
    RUNS_DIR,
    claim,
    host,
    read_run,
    run_dir_name,
    run_key,
)
from .trajectory import Trajectory

#: Per-run timeout when neither --timeout nor the engine profile's timeout_s sets one: long
#: enough for the largest default-suite run (seconds here) by two orders of magnitude, short
#: enough that a hung engine does not hold a suite for the night.
DEFAULT_TIMEOUT_S = 900.0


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
        self.progress = as_progress(progress)
        self._engines: dict[str, Engine] = {}
        self._lock = threading.Lock()

    def __getstate__(self) -> dict[str, Any]:  # shipped to a cluster node by submitit
        state = dict(self.__dict__)
        state.update(_engines={}, _lock=None, executor=None, progress=None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._lock = threading.Lock()
        self.progress = as_progress(None)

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
        """Version, support, plan (the native parameters), render, key and directory. Returns
        the finished outcome instead when the run cannot run (unsupported, render failed)."""
        case = get_case(spec.case)
        engine = self.engine(spec.engine)
        base = {"case": spec.case, "variant": spec.variant, "params": spec.params,
                "engine": spec.engine, "engine_version": None, "status": "error",
                "reason": "", "wall_s": None, "run_dir": None, "native_parameters": {},
                "observables": {}, "engine_adapter": engine.adapter}
        try:
            version = engine.version()
        except WorkbenchError as exc:
            base.update(status="unsupported", reason=str(exc))
            return self._finish_unrun(case, spec, base)
        base["engine_version"] = version
        support = engine.supports(spec.scenario)
        if not support.ok:
            base.update(status="unsupported", reason=support.reason)
            return self._finish_unrun(case, spec, base)
        try:  # plan once: what is reported is what is rendered
            plan = engine.plan(spec.scenario)
            base["native_parameters"] = dict(plan.native)
            bundle = engine.render_plan(plan)
        except Exception as exc:  # a translation bug must not take the suite down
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
        record.update({k: prep.base[k] for k in ("variant", "params", "native_parameters",
                                                 "engine_adapter")})
        trajectory = None
        if record["status"] == "ok":
            try:
                trajectory = Trajectory.load(prep.run_dir)
            except (OSError, ValueError) as exc:  # tables gone or unreadable: run it again
                self.progress.message(f"workbench: {prep.run_dir.name}: stored tables "
                                      f"unreadable ({exc}); running it again")
                return None
        record, checks = self._analyse(prep.spec, record, trajectory)
        return RunOutcome(jsonable(record), jsonable(checks), reused=True)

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
        write_record(prep, dict(record, status="running", reason="started"), [],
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
                trajectory = check_trajectory(trajectory, prep.run_dir, spec.scenario,
                                              engine.name)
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
                write_record(prep, record, [], done=False)
                raise
            except Exception as exc:  # an adapter bug: keep the evidence, carry on
                record.update(status="error", reason=f"{type(exc).__name__}: {exc}")
                trajectory = None
        record["ended"] = time.time()
        record["wall_s"] = record["ended"] - started
        if record["status"] == "interrupted":
            write_record(prep, record, [], done=False)
            return RunOutcome(jsonable(record), [])

        record, checks = self._analyse(spec, record, trajectory)
        record = jsonable(record)
        checks = jsonable(checks)
        write_record(prep, record, checks, done=True)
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
                models = self.engine(spec.engine).models
                checks = [c.to_dict() for c in
                          case.checks(spec.params, observables, spec.engine, spec.variant,
                                      models)]
            except Exception as exc:
                record.update(status="error",
                              reason=f"observables failed: {type(exc).__name__}: {exc}")
        checks += stability_checks(spec, record)
        if record["status"] in ("error", "timeout", "unstable") and not any(
                c["observable"] == "stability" for c in checks):
            checks = unrun_checks(case, spec, "error",
                                  f"run {record['status']}: {record['reason']}")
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
            stability_checks(spec, record)
            or unrun_checks(case, spec, "error", f"run {record['status']}: {record['reason']}"))
        with claim(prep.run_dir):
            current = read_run(prep.run_dir)
            if current is not None and current.get("key") == prep.key:
                return RunOutcome(current["record"], current["checks"])  # it finished after all
            prep.run_dir.mkdir(parents=True, exist_ok=True)
            record, checks = jsonable(record), jsonable(checks)
            write_record(prep, record, checks, done=done and status != "interrupted")
        return RunOutcome(record, checks)

    def _finish_unrun(self, case, spec: RunSpec, record: dict,
                      verdict: str = "unsupported") -> RunOutcome:
        return RunOutcome(jsonable(record), jsonable(unrun_checks(case, spec, verdict,
                                                                   record["reason"])))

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
            self.partial = self._summary(outcomes, specs)
            raise
        finally:
            self.progress.close()
        return self._summary(outcomes, specs)

    def _summary(self, outcomes: Sequence[RunOutcome | None], specs: Sequence[RunSpec]
                 ) -> dict[str, Any]:
        """The summary, with the cases' declarations (from the scenarios already planned) and
        the engines' (version, style, models)."""
        runs = [o.record for o in outcomes if o is not None]
        engines = [describe(self.engine(name))
                   for name in dict.fromkeys(r["engine"] for r in runs)]
        scenarios = {(s.case, s.variant): s.scenario for s in specs}
        return records.summary_of(outcomes, declarations(runs, scenarios), engines)

    def max_threads(self) -> int:
        """The most threads any engine of this runner uses (an executor sizes its slots)."""
        return max((e.profile.threads for e in self._engines.values()), default=1)
