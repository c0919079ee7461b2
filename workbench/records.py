"""Records: what a run leaves (its run.json), the check rows of runs that gave no tables, and
the suite's summary (summary.json), its exit status and its reading back.
"""

from __future__ import annotations

import json
import platform
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from comparisons.checks import stability_check, status_checks
from comparisons.pairwise import is_published
from own_solver import strict_json

from . import __version__
from .engines.base import InputBundle
from .errors import InputError
from .planning import RunSpec
from .store import RUN_FILE, STORE_SCHEMA_VERSION, atomic_write_json, host

SUMMARY_SCHEMA_VERSION = 1
FAILED_STATUSES = ("error", "timeout", "interrupted")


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


def jsonable(value: Any) -> Any:
    """A record as strict JSON (own_solver.strict_json): inf "inf", NaN null, paths text."""
    return strict_json.encode(value)


def write_record(prep: Prepared, record: dict, checks: list, *, done: bool) -> None:
    """The run's run.json: done or not, its record, checks, argv, times, versions, settings."""
    atomic_write_json(prep.run_dir / RUN_FILE, jsonable({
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


# --- check rows of runs that gave no tables ----------------------------------------------------
def unrun_checks(case, spec: RunSpec, verdict: str, reason: str) -> list[dict[str, Any]]:
    """One row per observable of the case, with the verdict (``unsupported``, ``error``) and the
    reason, the case's references and tolerances filled in."""
    params = case.resolve(spec.params)
    try:
        references = case.theory(params)
    except Exception:  # noqa: BLE001 - the rows must be written whatever the theory does
        references = {}
    tolerances = {o.name: case.tolerance_for(o.name, params) for o in case.observables}
    return [c.to_dict() for c in status_checks(
        case=spec.case, variant=spec.variant, engine=spec.engine,
        observables=[o.name for o in case.observables], verdict=verdict, reason=reason,
        references=references, tolerances=tolerances)]


def stability_checks(spec: RunSpec, record: dict) -> list[dict[str, Any]]:
    """A variant run above the critical time step expects a detected blow-up."""
    if not spec.expect_unstable:
        return []
    if record["status"] == "unstable":
        record["status_expected"] = True
    return [stability_check(case=spec.case, variant=spec.variant, engine=spec.engine,
                            status=record["status"]).to_dict()]


# --- the summary ------------------------------------------------------------------------------
def summary_of(outcomes: Sequence[RunOutcome | None], cases: Sequence[dict[str, Any]] = (),
               engines: Sequence[dict[str, Any]] = ()) -> dict[str, Any]:
    """summary.json: the runs and checks in the order of the outcomes, plus what the cases and
    engines declare for the reports (``cases``: notes, focus and theory curves; ``engines``:
    versions, styles, models)."""
    out: dict[str, Any] = {"schema_version": SUMMARY_SCHEMA_VERSION,
                           "runs": [o.record for o in outcomes if o is not None],
                           "checks": [c for o in outcomes if o is not None for c in o.checks]}
    if cases:
        out["cases"] = list(cases)
    if engines:
        out["engines"] = list(engines)
    return out


def write_summary(out_dir: Path, summary: dict[str, Any]) -> Path:
    path = Path(out_dir) / "summary.json"
    atomic_write_json(path, summary)
    return path


def exit_status(summary: dict[str, Any], specs: Sequence[RunSpec]) -> int:
    """3 some run errored, timed out, was interrupted or went unstable unexpectedly;
    1 some check failed; 0 otherwise — over the runs of ``specs`` (the command just run; runs
    of earlier commands kept in the same folder are reported, not counted). A published-curve
    score judges a figure's group of runs (its variant is ``figure=<name>``): its fail counts
    when this command ran that engine on that case."""
    mine = {(s.case, s.variant, s.engine) for s in specs}
    ran = {(s.case, s.engine) for s in specs}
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
    if any(c["verdict"] == "fail" and ((c["case"], c["variant"], c["engine"]) in mine
                                       or (is_published(c) and (c["case"], c["engine"]) in ran))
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
