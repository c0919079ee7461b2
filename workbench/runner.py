"""Plan and execute runs: case variant x engine -> run directory -> observables -> checks.

Planning builds every scenario first, so bad input fails (exit 2) before anything runs. Each run
goes through the named stages render -> run -> read -> sanity -> observe -> check; a failed run
keeps its evidence in its directory and never stops the rest of the suite.
"""

from __future__ import annotations

import json
import math
import platform
import shutil
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import __version__
from .cases import get_case
from .engines import Engine, get_engine
from .errors import EngineRunError, InputError, WorkbenchError
from .profile import Config
from .scenario import Scenario
from .store import RUN_FILE, atomic_write_json, host, read_run, run_dir_name, run_key
from .timestep import critical_time_step

SUMMARY_SCHEMA_VERSION = 1
DEFAULT_TIMEOUT_S = 900.0


@dataclass(frozen=True)
class RunSpec:
    """One case variant on one engine, fully resolved and validated."""

    case: str
    variant: str
    params: dict[str, Any]
    engine: str
    scenario: Scenario
    expect_unstable: bool = False


@dataclass
class RunOutcome:
    record: dict[str, Any]
    checks: list[dict[str, Any]] = field(default_factory=list)


def _jsonable(value: Any) -> Any:
    if isinstance(value, float):
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return None if math.isnan(value) else value
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if hasattr(value, "item"):  # numpy scalars
        return _jsonable(value.item())
    return value


def plan(case_names: Sequence[str], engines: Sequence[Engine],
         variants: Callable[[Any], list[dict[str, Any]]]) -> list[RunSpec]:
    """Every (variant, engine) pair, in the order requested; raises InputError on bad input."""
    specs = []
    for name in case_names:
        case = get_case(name)
        for overrides in variants(case):
            params = case.resolve(overrides)
            scenario = case.build(params)
            dt_crit = critical_time_step(scenario).dt_crit_s
            expect_unstable = bool(scenario.force_dt and scenario.dt_s > dt_crit)
            variant = case.variant(params)
            for engine in engines:
                specs.append(RunSpec(case.name, variant, params, engine.name, scenario,
                                     expect_unstable))
    return specs


class Runner:
    def __init__(self, out_dir: Path, config: Config, *, jobs: int = 1,
                 timeout_s: float | None = None, force: bool = False,
                 progress: Callable[[str], None] | None = None) -> None:
        self.out_dir = Path(out_dir)
        self.config = config
        self.jobs = max(1, int(jobs))
        self.timeout_s = timeout_s
        self.force = force
        self.progress = progress or (lambda msg: None)
        self._engines: dict[str, Engine] = {}
        self._lock = threading.Lock()

    def engine(self, name: str) -> Engine:
        with self._lock:
            if name not in self._engines:
                self._engines[name] = get_engine(name, self.config)
            return self._engines[name]

    # --- one run -------------------------------------------------------------------------
    def execute(self, spec: RunSpec) -> RunOutcome:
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
        if not support.ok:
            base.update(status="unsupported", reason=support.reason)
            return self._finish_unrun(case, spec, base)

        try:
            bundle = engine.render(spec.scenario)
        except Exception as exc:  # a template that cannot express the scenario: evidence, go on
            base.update(status="error", reason=f"render failed: {type(exc).__name__}: {exc}")
            return self._finish_unrun(case, spec, base, verdict="error")
        timeout = self.timeout_s or engine.profile.timeout_s or DEFAULT_TIMEOUT_S
        key = run_key(spec.scenario.canonical_json(), bundle.files, engine.name, version,
                      {"timeout_s": timeout})
        run_dir = self.out_dir / "runs" / run_dir_name(spec.case, engine.name, spec.variant, key)
        base["run_dir"] = str(run_dir)
        done = None if self.force else read_run(run_dir)
        if done is not None and done.get("status") in ("ok", "unstable"):
            self.progress(f"reused {run_dir.name}")
            return RunOutcome(done["record"], done["checks"])
        if run_dir.exists():
            self._set_aside(run_dir)
        run_dir.mkdir(parents=True)

        started = time.time()
        record = dict(base)
        try:
            run_record = engine.run(bundle, run_dir, timeout)
            record["argv"] = run_record.argv
            record["exit_code"] = run_record.returncode
            trajectory = engine.read(run_dir)
            trajectory.write(run_dir)
            record["status"] = "ok"
        except EngineRunError as exc:
            record.update(status=exc.status, reason=str(exc).splitlines()[0],
                          argv=exc.argv, exit_code=exc.returncode)
            trajectory = None
        except KeyboardInterrupt:
            record.update(status="interrupted", reason="interrupted by the user (Ctrl-C)")
            record["wall_s"] = time.time() - started
            self._write_record(run_dir, record, [], done=False)
            raise
        except Exception as exc:  # an adapter bug: keep the evidence, carry on
            record.update(status="error", reason=f"{type(exc).__name__}: {exc}")
            trajectory = None
        record["wall_s"] = time.time() - started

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
            checks += [self._error_check(spec, obs.name, record)
                       for obs in case.observables]
        record = _jsonable(record)
        checks = _jsonable(checks)
        self._write_record(run_dir, record, checks, done=True)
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

    def _write_record(self, run_dir: Path, record: dict, checks: list, *, done: bool) -> None:
        atomic_write_json(run_dir / RUN_FILE, _jsonable({
            "done": done, "status": record["status"], "record": record, "checks": checks,
            "host": host(), "python": sys.version.split()[0], "platform": platform.platform(),
            "workbench_version": __version__, "written": time.time()}))

    @staticmethod
    def _set_aside(run_dir: Path) -> None:
        """Keep the evidence of an earlier unfinished or failed attempt of the same run."""
        attempts = run_dir.parent.parent / "attempts"
        attempts.mkdir(parents=True, exist_ok=True)
        target = attempts / f"{run_dir.name}-{time.strftime('%Y%m%dT%H%M%S')}"
        n = 0
        while target.exists():
            n += 1
            target = target.with_name(f"{target.name}-{n}")
        shutil.move(str(run_dir), str(target))

    # --- a suite -------------------------------------------------------------------------
    def run_all(self, specs: Sequence[RunSpec]) -> dict[str, Any]:
        outcomes: list[RunOutcome | None] = [None] * len(specs)
        n_done, n_failed = 0, 0
        total = len(specs)
        with ThreadPoolExecutor(max_workers=self.jobs) as pool:
            futures: dict[Future, int] = {pool.submit(self.execute, s): i
                                          for i, s in enumerate(specs)}
            pending = set(futures)
            try:
                while pending:
                    finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                    for fut in finished:
                        i = futures[fut]
                        outcomes[i] = fut.result()
                        n_done += 1
                        status = outcomes[i].record["status"]
                        if status in ("error", "timeout", "interrupted") or (
                                status == "unstable" and not specs[i].expect_unstable):
                            n_failed += 1
                        self.progress(f"[{n_done}/{total}] {specs[i].case} {specs[i].variant} "
                                      f"{specs[i].engine}: {status}"
                                      + (f" ({n_failed} failed so far)" if n_failed else ""))
            except KeyboardInterrupt:
                for fut in pending:
                    fut.cancel()
                raise
        summary = {"schema_version": SUMMARY_SCHEMA_VERSION,
                   "runs": [o.record for o in outcomes if o is not None],
                   "checks": [c for o in outcomes if o is not None for c in o.checks]}
        return summary


def write_summary(out_dir: Path, summary: dict[str, Any]) -> Path:
    path = Path(out_dir) / "summary.json"
    atomic_write_json(path, summary)
    return path


def exit_status(summary: dict[str, Any], specs: Sequence[RunSpec]) -> int:
    """3 some run errored, timed out, was interrupted or went unstable unexpectedly;
    1 some check failed; 0 otherwise."""
    expected = {(s.case, s.variant, s.engine) for s in specs if s.expect_unstable}
    for run in summary["runs"]:
        status = run["status"]
        if status in ("error", "timeout", "interrupted"):
            return 3
        if status == "unstable" and (run["case"], run["variant"], run["engine"]) not in expected:
            return 3
    if any(c["verdict"] == "fail" for c in summary["checks"]):
        return 1
    return 0


def load_summary(out_dir: Path) -> dict[str, Any]:
    path = Path(out_dir) / "summary.json"
    if not path.exists():
        raise InputError("DIR", str(out_dir), "a results directory containing summary.json")
    return json.loads(path.read_text())
