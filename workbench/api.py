"""The Python API: ``workbench.run`` and ``workbench.load`` (docs/api.md).

``run`` is ``workbench run`` called from Python: the same planning, runs, checks, results folder
and exit status, through the one code path the command line uses (:mod:`workbench.session`),
and the same :class:`~workbench.errors.InputError` messages for bad input. It takes parameter
values as Python numbers and booleans as well as the command line's text; both go through the
case's own parameter parsing, so ``restitution=0.5`` and ``"0.5"`` are the same variant with
the same run key. It prints nothing unless asked (``progress=True``).

``load`` reads a results folder the same way, and both return :class:`Results`: the
``summary.json`` as read back from the folder, its runs and checks as pandas DataFrames with
the summary's columns, one-row-per-run tables of the observables and parameters, and
``write_report``.

pandas is imported when a table is first asked for, so ``import workbench`` stays light.
"""

from __future__ import annotations

import html
import os
import sys
import warnings
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from comparisons.checks import CHECK_FIELDS

from .engines import ENGINE_NAMES
from .errors import InputError
from .profile import load_config
from .records import exit_status, load_summary
from .request import MAX_SWEEP_VALUES, output_dir, positive_int, select_engines, variants_factory

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["Results", "load", "run"]

#: The columns that name a run in the one-row-per-run tables.
RUN_KEY = ("case", "variant", "engine", "status")


# --- the results -------------------------------------------------------------------------------
@dataclass(frozen=True)
class _RunKey:
    """What ``records.exit_status`` reads of a run spec, for the runs of a loaded folder."""

    case: str
    variant: str
    engine: str
    expect_unstable: bool


def _folder_status(summary: Mapping[str, Any]) -> int:
    """The exit status ``workbench run`` gives when every run of the summary is its own: a run
    recorded as an expected blow-up (``status_expected``) does not count as a failure."""
    keys = [_RunKey(r["case"], r["variant"], r["engine"], bool(r.get("status_expected")))
            for r in summary["runs"]]
    return exit_status(summary, keys)


def _run_fields() -> tuple[str, ...]:
    """The fields every run of summary.json has, in the contract's order: the schema's."""
    from comparisons.schema import load_schema

    return tuple(load_schema()["$defs"]["run"]["required"])


def _frame(rows: Sequence[Mapping[str, Any]], fixed: Sequence[str]) -> pd.DataFrame:
    """One row per dict: the ``fixed`` columns first, in order, then any further keys in the
    order they first appear (nested dicts stay dicts)."""
    import pandas as pd

    columns = list(fixed) + [k for k in dict.fromkeys(k for r in rows for k in r)
                             if k not in fixed]
    return pd.DataFrame([[r.get(c) for c in columns] for r in rows], columns=columns)


@dataclass(frozen=True)
class Results:
    """A results folder: its ``summary.json`` (``summary``, as written), where it is
    (``out``) and the exit status ``workbench run`` gave for it (``exit_status``: 0 all good,
    1 some check failed, 3 some run failed or blew up unexpectedly).

    ``runs`` and ``checks`` are pandas DataFrames with the summary's columns (a fresh one per
    access; ``null`` is None or NaN); ``observables()`` and ``params()`` spread those dicts into
    one column each; ``write_report`` writes the reports.
    """

    summary: dict[str, Any]
    out: Path
    exit_status: int

    @property
    def runs(self) -> pd.DataFrame:
        """One row per run: ``case``, ``variant``, ``params`` (a dict), ``engine``,
        ``engine_version``, ``status``, ``reason``, ``wall_s``, ``run_dir``,
        ``native_parameters`` and ``observables`` (dicts), then the record's further keys."""
        return _frame(self.summary["runs"], _run_fields())

    @property
    def checks(self) -> pd.DataFrame:
        """One row per check, the Check fields in order: ``case``, ``variant``, ``engine``,
        ``observable``, ``value``, ``reference``, ``reference_kind``, ``abs_error``,
        ``rel_error``, ``tolerance``, ``tolerance_kind``, ``verdict``, ``reason``."""
        return _frame(self.summary["checks"], CHECK_FIELDS)

    def _spread(self, field: str, case: str | None) -> pd.DataFrame:
        from own_solver import strict_json

        runs = self.summary["runs"]
        if case is not None:
            cases = list(dict.fromkeys(r["case"] for r in runs))
            if case not in cases:
                raise InputError("case", case, "a case of these results: "
                                 + (", ".join(cases) or "(none: no runs)"))
            runs = [r for r in runs if r["case"] == case]
        rows = [{**{k: r[k] for k in RUN_KEY}, **strict_json.decode(r.get(field) or {})}
                for r in runs]
        return _frame(rows, RUN_KEY)

    def observables(self, case: str | None = None) -> pd.DataFrame:
        """One row per run (of ``case``, or all), ``case``, ``variant``, ``engine``,
        ``status``, then one column per observable (SI; NaN where not measured or not an
        observable of that run's case)."""
        frame = self._spread("observables", case)
        value_columns = [c for c in frame.columns if c not in RUN_KEY]
        return frame.astype({c: float for c in value_columns})

    def params(self, case: str | None = None) -> pd.DataFrame:
        """One row per run (of ``case``, or all), ``case``, ``variant``, ``engine``,
        ``status``, then one column per parameter with its typed value (``inf`` a float,
        ``auto`` None), defaults included."""
        return self._spread("params", case)

    def write_report(self, formats: str | Iterable[str] | None = None,
                     out: str | os.PathLike | None = None) -> Path:
        """Write the reports (``html``, ``md``, ``json``, ``junit``; any of them, default all)
        into ``out`` (default: the results folder itself) and return the main one's path
        (``report.html`` when written, else the first format's file). Into another folder the
        runs' directories are recorded as absolute paths, so the report still finds them."""
        from comparisons.report import FORMATS, relocated, write_reports

        formats = FORMATS if formats is None else formats
        wanted = [formats] if isinstance(formats, str) else list(formats)
        bad = [f for f in wanted if f not in FORMATS]
        if bad or not wanted:
            raise InputError("formats", bad[0] if bad else wanted,
                             f"one or more of {', '.join(FORMATS)}")
        target = Path(self.out if out is None else output_dir(os.fspath(out)))
        return write_reports(target, relocated(self.summary, Path(self.out), target),
                             list(dict.fromkeys(wanted)))

    # --- an overview for the console and for notebooks ------------------------------------
    def _counts(self) -> tuple[Counter, Counter]:
        return (Counter(r["status"] for r in self.summary["runs"]),
                Counter(c["verdict"] for c in self.summary["checks"]))

    def __repr__(self) -> str:
        statuses, verdicts = self._counts()
        engines = sorted({r["engine"] for r in self.summary["runs"]})

        def text(counter: Counter) -> str:
            return ", ".join(f"{k} {n}" for k, n in sorted(counter.items()))

        return (f"<workbench Results {str(self.out)!r}: exit status {self.exit_status}; "
                f"{sum(statuses.values())} runs ({text(statuses) or 'none'}) on "
                f"{', '.join(engines) or 'no engine'}; {sum(verdicts.values())} checks "
                f"({text(verdicts) or 'none'})>")

    def _repr_html_(self) -> str:
        """A table per (case, engine) of runs by status and checks by verdict, then the first
        ten failed and errored checks with their reasons."""
        rows: dict[tuple[str, str], tuple[Counter, Counter]] = {}
        for r in self.summary["runs"]:
            rows.setdefault((r["case"], r["engine"]), (Counter(), Counter()))[0][r["status"]] += 1
        for c in self.summary["checks"]:
            rows.setdefault((c["case"], c["engine"]), (Counter(), Counter()))[1][c["verdict"]] += 1
        e = html.escape

        def cell(counter: Counter) -> str:
            return e(", ".join(f"{n} {k}" for k, n in sorted(counter.items())))

        body = "".join(f"<tr><td>{e(case)}</td><td>{e(engine)}</td><td>{cell(st)}</td>"
                       f"<td>{cell(vd)}</td></tr>"
                       for (case, engine), (st, vd) in rows.items())
        fails = [c for c in self.summary["checks"] if c["verdict"] in ("fail", "error")]
        failed = "".join(f"<li>{e(c['verdict'])}: {e(c['case'])} {e(c['variant'])} "
                         f"{e(c['engine'])} {e(c['observable'])}: {e(c['reason'] or '')}</li>"
                         for c in fails[:10])
        more = f"<li>… and {len(fails) - 10} more</li>" if len(fails) > 10 else ""
        return (f"<div><p><b>workbench results</b> <code>{e(str(self.out))}</code>, exit "
                f"status {self.exit_status}</p><table><thead><tr><th>case</th><th>engine</th>"
                f"<th>runs</th><th>checks</th></tr></thead><tbody>{body}</tbody></table>"
                + (f"<ul>{failed}{more}</ul>" if fails else "") + "</div>")


def load(dir: str | os.PathLike) -> Results:
    """The results folder ``dir`` (what ``workbench run`` or :func:`run` wrote): its
    ``summary.json`` read back, its exit status as if every run in it were this command's.
    A folder without a readable ``summary.json`` is bad input (InputError naming ``DIR``)."""
    out = Path(dir)
    summary = load_summary(out)
    return Results(summary, out, _folder_status(summary))


# --- running -------------------------------------------------------------------------------
def _names(field: str, value: str | Iterable[str] | None) -> tuple[str, ...] | None:
    """A name or several, as a tuple; None stays None."""
    if value is None:
        return None
    if isinstance(value, str):
        return (value,)
    if isinstance(value, Iterable) and not isinstance(value, Mapping):
        names = tuple(value)
        if all(isinstance(n, str) for n in names):
            return names
    raise InputError(field, value, "a name or a list of names")


def _params(params: Mapping[str, Any] | None) -> dict[str, Any]:
    """``params`` as {name: value}; the values are parsed by each case's parameters later."""
    if params is None:
        return {}
    if not isinstance(params, Mapping) or not all(isinstance(k, str) for k in params):
        raise InputError("params", params, "a dict {parameter name: value}, e.g. "
                         "{'restitution': 0.5}")
    return dict(params)


def _sweep(sweep: Mapping[str, Any] | None, params: Mapping[str, Any]
           ) -> list[tuple[str, list[Any]]]:
    """``sweep`` as (name, values) pairs, each a non-empty list of at most MAX_SWEEP_VALUES
    values and not also in ``params``; two values that are the same variant are refused when
    the variants are planned."""
    if sweep is None:
        return []
    if not isinstance(sweep, Mapping) or not all(isinstance(k, str) for k in sweep):
        raise InputError("sweep", sweep, "a dict {parameter name: [values]}, e.g. "
                         "{'restitution': [0.2, 0.5, 0.8]}")
    out = []
    for name, values in sweep.items():
        if isinstance(values, str | bytes | Mapping) or not isinstance(values, Iterable):
            raise InputError(f"sweep[{name!r}]", values, "a list of values, e.g. [0.2, 0.5]")
        values = list(values)
        if not 1 <= len(values) <= MAX_SWEEP_VALUES:
            raise InputError(f"sweep[{name!r}]", f"{len(values)} values",
                             f"1 to {MAX_SWEEP_VALUES} values")
        if name in params:
            raise InputError("sweep", name, f"a parameter not also given in params "
                             f"({name}={params[name]!r})")
        out.append((name, values))
    return out


def _fresh(folder: Path) -> Path:
    """The default results folder, made unique: a notebook can start two runs within the same
    second of the folder's time stamp, and the second must not re-check the first's runs."""
    candidate, n = folder, 1
    while candidate.exists():
        n += 1
        candidate = folder.with_name(f"{folder.name}-{n}")
    return candidate


def run(cases: str | Sequence[str] | None = None, engines: str | Sequence[str] | None = None,
        params: Mapping[str, Any] | None = None, sweep: Mapping[str, Sequence[Any]] | None = None,
        out: str | os.PathLike | None = None, jobs: int | None = None, *,
        suite: str | None = None, timeout_s: float | None = None, force: bool = False,
        config: str | os.PathLike | None = None, report: bool = True,
        progress: bool = False) -> Results:
    """Run ``cases`` on ``engines`` and check them: ``workbench run`` from Python.

    * ``cases``: a case name or a list of them; None runs ``suite`` (default: the default
      suite), as the command line does without CASE.
    * ``engines``: an engine name or a list (``--engine``); None: every available engine.
    * ``params``: {name: value} for every case (``--set``); values as Python numbers, booleans
      or None (``auto``), or as the command line's text.
    * ``sweep``: {name: [values]} (``--sweep``); several names run every combination.
    * ``out``: the results folder (``--out``; default a fresh ``results/run-<time>``); a rerun
      into the same folder reuses its finished runs, ``force=True`` redoes them.
    * ``jobs``: runs at a time (default: the cores); ``timeout_s`` per run; ``config`` the
      engines' TOML file (``--config``).
    * ``report``: write report.html, report.md and junit.xml as the command line does
      (default); False writes summary.json only, which is all the tables need, and saves the
      seconds report.html takes to draw (``Results.write_report`` writes them later).
    * ``progress``: print each finished run (default: print nothing).

    Returns the :class:`Results` of the folder, with this command's exit status. Bad input
    raises InputError with the command line's message (naming its option or the parameter)
    before anything is written; Ctrl-C stops the engines, writes the finished runs' summary
    and raises KeyboardInterrupt.
    """
    from .progress import Progress
    from .session import RUN_REPORT_FORMATS, Request, plan_session, timeout_seconds

    case_names = _names("cases", cases)
    engine_names = _names("engines", engines)
    jobs = positive_int("--jobs", jobs)
    timeout = timeout_seconds(timeout_s)
    folder = output_dir(None if out is None else os.fspath(out))
    if out is None:
        folder = _fresh(folder)
    settings = load_config(config, known_engines=ENGINE_NAMES)
    sets = _params(params)
    sweeps = _sweep(sweep, sets)
    request = Request(cases=case_names or (), suite=suite,
                      variants=variants_factory(sets, sweeps), overridden=bool(sets or sweeps),
                      engines=engine_names or None, out=folder, config=settings, jobs=jobs,
                      timeout_s=timeout, force=bool(force))
    names = list(engine_names) if engine_names else None
    session = plan_session(request, lambda cfg: select_engines(names, cfg),
                           Progress(sys.stdout) if progress else None)
    for warning in session.warnings:
        warnings.warn(f"workbench: {warning}", stacklevel=2)
    try:
        summary = session.execute()
    except KeyboardInterrupt:
        session.save_partial()
        raise
    done = session.finish(summary, formats=RUN_REPORT_FORMATS if report else ())
    # read back from the folder, so the tables hold exactly what summary.json holds
    return Results(load_summary(folder), folder, done.exit_status)
