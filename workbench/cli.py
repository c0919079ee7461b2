"""The ``workbench`` command line (docs/contracts.md contract).

Exit codes, first that applies: 2 bad input (nothing run); 3 some run errored, timed out, was
interrupted or went unstable where the variant did not expect it; 1 some check failed; 0 otherwise.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .engines import ENGINE_NAMES, all_engines, check_engine_name, get_engine
from .errors import InputError, WorkbenchError
from .profile import Config, load_config
from .suite import named_suite

EXIT_OK, EXIT_FAIL, EXIT_INPUT, EXIT_RUN = 0, 1, 2, 3
#: A sweep of more values than this is refused (each value is a run on every engine).
MAX_SWEEP_VALUES = 10_000


class _Parser(argparse.ArgumentParser):
    """Bad usage is bad input like any other: the same message shape and exit status 2."""

    def error(self, message: str):  # noqa: D401 - argparse's hook
        sys.stderr.write(self.format_usage())
        raise InputError("command line", message, f"the usage above (see {self.prog} --help)")


def parse_assignment(text: str, option: str = "--set") -> tuple[str, str]:
    name, sep, value = text.partition("=")
    if not sep or not name.strip() or not value.strip():
        raise InputError(option, text, "NAME=VALUE, e.g. restitution=0.5")
    return name.strip(), value.strip()


def parse_sweep(text: str) -> tuple[str, list[str]]:
    """``P=V1,V2,...`` or ``P=start:stop:count`` (count values, both ends included), at most
    ``MAX_SWEEP_VALUES`` values, none twice."""
    name, value = parse_assignment(text, "--sweep")
    if ":" in value:
        parts = value.split(":")
        if len(parts) != 3:
            raise InputError("--sweep", text, "NAME=start:stop:count, e.g. restitution=0.1:1:10")
        try:
            start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
        except ValueError as exc:
            raise InputError("--sweep", text, "numbers start, stop and an integer count") from exc
        if not 2 <= count <= MAX_SWEEP_VALUES:
            raise InputError("--sweep count", count, f"an integer in [2, {MAX_SWEEP_VALUES}]")
        if not (math.isfinite(start) and math.isfinite(stop)) or start == stop:
            raise InputError("--sweep", text, "finite, different start and stop")
        step = (stop - start) / (count - 1)
        values = [repr(start + k * step) if k < count - 1 else repr(stop) for k in range(count)]
        return name, values
    values = [v.strip() for v in value.split(",")]
    if any(not v for v in values):
        raise InputError("--sweep", text, "NAME=V1,V2,... with no empty value")
    if len(values) > MAX_SWEEP_VALUES:
        raise InputError("--sweep", f"{len(values)} values", f"at most {MAX_SWEEP_VALUES}")
    twice = sorted({v for v in values if values.count(v) > 1})
    if twice:
        raise InputError("--sweep", text, "each value once", f"{twice[0]!r} appears twice")
    return name, values


def _config(args) -> Config:
    return load_config(getattr(args, "config", None), known_engines=ENGINE_NAMES)


# --- doctor ------------------------------------------------------------------------------
def cmd_doctor(args) -> int:
    rows = []
    for engine in all_engines(_config(args)):
        av = engine.availability()
        rows.append({"name": engine.name, "available": av.available, "version": av.version,
                     "reason": av.reason, "executable": av.executable,
                     "capabilities": engine.capabilities() if av.available else []})
    if args.json:
        print(json.dumps(rows, indent=1))
    else:
        for r in rows:
            state = f"available  {r['version']}" if r["available"] else "MISSING"
            print(f"{r['name']:9s} {state}")
            if r["reason"]:
                print(f"          {r['reason']}")
            if r["capabilities"]:
                print(f"          capabilities: {', '.join(r['capabilities'])}")
    return EXIT_OK


# --- cases / explain / render ------------------------------------------------------------
def cmd_cases(args) -> int:
    from .cases import all_cases

    data = [case.describe() for case in all_cases()]
    if args.json:
        print(json.dumps(data, indent=1))
    else:
        for c in data:
            print(f"{c['name']}: {c['description']}")
            for p in c["parameters"]:
                unit = f" [{p['unit']}]" if p["unit"] else ""
                print(f"    {p['name']}{unit} = {p['default']}  {p['range']}  {p['meaning']}")
            print("  observables: " + ", ".join(o["name"] for o in c["observables"]))
    return EXIT_OK


def _sets(args) -> dict[str, str]:
    out: dict[str, str] = {}
    for text in args.set or []:
        name, value = parse_assignment(text)
        if name in out:
            raise InputError("--set", text, f"each parameter once ({name} is already set to "
                             f"{out[name]!r})")
        out[name] = value
    return out


def _sweeps(args, sets: dict[str, str]) -> list[tuple[str, list[str]]]:
    sweeps = [parse_sweep(s) for s in args.sweep or []]
    names = [n for n, _ in sweeps]
    for name in names:
        if names.count(name) > 1:
            raise InputError("--sweep", name, "each parameter swept once (give all its values "
                             "in one --sweep)")
        if name in sets:
            raise InputError("--sweep", name, f"a parameter not also given with --set "
                             f"({name}={sets[name]})")
    return sweeps


def cmd_explain(args) -> int:
    from .cases import get_case
    from .timestep import critical_time_step

    case = get_case(args.case)
    params = case.resolve(_sets(args))
    scenario = case.build(params)
    est = critical_time_step(scenario)
    story = case.explain(params)
    print(f"# {case.name}: {case.description}\n")
    print("## Parameters")
    for name, value in params.items():
        print(f"  {name} = {value}")
    print("\n## Theory")
    for obs, ref in case.theory(params).items():
        note = "" if ref.valid else f"  (not comparable: {ref.reason})"
        print(f"  {obs} = {ref.value!r}{note}")
    print(f"\n## Time step\n  dt = {scenario.dt_s:.6g} s, dt_crit = {est.dt_crit_s:.6g} s "
          f"(limited by {est.limited_by}), Rayleigh time = {est.rayleigh_s:.6g} s, "
          f"{scenario.n_steps} steps ({story['dt_source']}; "
          f"{story['steps_per_time_scale']:.0f} steps per {story['time_scale_s']:.4g} s "
          f"contact time)")
    print("\n## Native parameters per engine")
    for engine in all_engines(_config(args)):
        if not engine.available():
            print(f"  {engine.name}: not available ({engine.availability().reason})")
            continue
        support = engine.supports(scenario)
        if not support.ok:
            print(f"  {engine.name}: unsupported — {support.reason}")
            continue
        native = engine.native_parameters(scenario)
        print(f"  {engine.name} {engine.version()}:")
        for k, v in native.items():
            print(f"      {k} = {v}")
    return EXIT_OK


def cmd_render(args) -> int:
    from .cases import get_case

    case = get_case(args.case)
    engine = get_engine(check_engine_name(args.engine), _config(args))
    scenario = case.build(case.resolve(_sets(args)))
    support = engine.supports(scenario)
    if not support.ok:
        print(f"# {engine.name} cannot run this scenario: {support.reason}", file=sys.stderr)
        return EXIT_INPUT
    bundle = engine.render(scenario)
    for name, text in bundle.files.items():
        print(f"===== {name} =====")
        print(text)
    return EXIT_OK


# --- run ---------------------------------------------------------------------------------
def _variants_factory(sets: dict[str, str], sweeps: list[tuple[str, list[str]]]):
    def variants(case) -> list[dict[str, Any]]:
        if not sweeps:
            return [dict(sets)]
        names = [n for n, _ in sweeps]
        out = []
        for combo in itertools.product(*(vals for _, vals in sweeps)):
            v = dict(sets)
            v.update(zip(names, combo, strict=True))
            out.append(v)
        return out
    return variants


def _select_engines(args, config: Config):
    if args.engine:
        twice = sorted({n for n in args.engine if args.engine.count(n) > 1})
        if twice:
            raise InputError("--engine", twice[0], "each engine once")
        engines = []
        for name in args.engine:
            engine = get_engine(check_engine_name(name), config)
            if not engine.available():
                _refuse_configured(engine)
                raise InputError("--engine", name, "an available engine (see workbench doctor)",
                                 engine.availability().reason)
            engines.append(engine)
        return engines
    engines = []
    for engine in all_engines(config):
        if engine.available():
            engines.append(engine)
        else:
            _refuse_configured(engine)
    return engines


def _refuse_configured(engine) -> None:
    """A configuration file that names an executable that cannot be used is bad input (exit
    2, naming the file, the key and the value), not an engine silently left out."""
    if engine.profile.executable:
        raise InputError(f"{engine.profile.source}: [engines.{engine.name}] executable",
                         engine.profile.executable,
                         "the path of an executable file that runs the engine",
                         engine.availability().reason)


def _positive_int(option: str, value, *, allow_none: bool = True) -> int | None:
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise InputError(option, value, "an integer >= 1")
    return value


def _output_dir(text: str | None) -> Path:
    """The --out folder: it must be a writable folder or creatable as one (and its ``runs``
    a folder); nothing is created here, so bad input writes nothing."""
    out = Path(text or f"results/run-{time.strftime('%Y%m%d-%H%M%S')}")
    shown = str(out)
    try:
        if out.exists() and not out.is_dir():
            raise InputError("--out", shown, "a folder (this is an existing file)")
        if (out / "runs").exists() and not (out / "runs").is_dir():
            raise InputError("--out", shown, "a results folder whose runs/ is a folder (here "
                             "runs is a file)")
        probe = out
        while not probe.exists():
            probe = probe.parent
        if not probe.is_dir() or not os.access(probe, os.W_OK | os.X_OK):
            raise InputError("--out", shown, "a folder this user can write (or create)",
                             f"{probe} is not writable")
        if probe.resolve().parts[:2] in (("/", "proc"), ("/", "sys")):
            raise InputError("--out", shown, "a folder outside /proc and /sys")
    except (OSError, ValueError) as exc:
        raise InputError("--out", shown, "a usable folder path", str(exc)) from exc
    return out


def cmd_run(args) -> int:
    import signal

    from comparisons.report import complete_summary, write_reports

    from .executors import SlurmOptions, make_executor
    from .planning import RunSettings, expand, mpi_capable, plan_variants
    from .progress import Progress
    from .records import exit_status, write_summary
    from .runner import Runner

    # runner options first: a bad one is refused before any engine is probed
    ranks = _positive_int("--mpi-ranks", args.mpi_ranks, allow_none=False)
    jobs = _positive_int("--jobs", args.jobs)
    if args.timeout is not None and not (args.timeout > 0 and math.isfinite(args.timeout)):
        raise InputError("--timeout", args.timeout, "a positive finite number of seconds")
    slurm_opts = None
    if args.executor == "slurm":
        slurm_opts = SlurmOptions(partition=args.slurm_partition,
                                  time_min=_positive_int("--slurm-time-min", args.slurm_time_min,
                                                         allow_none=False),
                                  cpus_per_task=_positive_int("--slurm-cpus-per-task",
                                                              args.slurm_cpus_per_task))
    elif (args.slurm_partition is not None or args.slurm_cpus_per_task is not None
          or args.slurm_time_min != 60):
        raise InputError("--slurm-*", "(with --executor local)",
                         "SLURM options only with --executor slurm")
    out = _output_dir(args.out)
    config = _config(args)
    sets = _sets(args)
    sweeps = _sweeps(args, sets)
    say = Progress(sys.stdout).message
    # every case and parameter validated, each variant built once, before any engine is probed
    if args.cases and args.suite:
        raise InputError("--suite", args.suite, "no CASE with a named suite",
                         "run the suite, or the cases")
    if args.cases:
        variants = plan_variants(args.cases, _variants_factory(sets, sweeps), progress=say)
    elif sets or sweeps:
        raise InputError("--set/--sweep", "(no CASE)", "name a CASE to set parameters of")
    else:
        variants = []
        for case_name, variant_list in named_suite(args.suite or "default"):
            variants += plan_variants([case_name], lambda case, vl=variant_list: vl)
    engines = _select_engines(args, config)
    if ranks > 1:
        serial = [e.name for e in engines if not mpi_capable(e)]
        parallel = [e.name for e in engines if mpi_capable(e)]
        if args.engine and serial:
            under_mpi = [e.name for e in all_engines(config) if mpi_capable(e)]
            raise InputError("--mpi-ranks", ranks, "1 for engines without MPI; MPI runs on "
                             + " and ".join(under_mpi), f"not on {', '.join(serial)}")
    if args.engine:  # an engine asked for by name must be able to run every variant's length
        for v in variants:
            for engine in engines:
                why = engine.step_limit(v.scenario)
                if why:
                    raise InputError(f"{v.case} {v.variant} on {engine.name}", why,
                                     f"a run of at most {engine.max_steps} steps",
                                     "shorten duration_s or use a larger time step")
    if jobs is None:  # default: every core busy, none oversubscribed
        jobs = max(1, (os.cpu_count() or 1) // ranks)
    specs = expand(variants, engines)
    executor = make_executor(args.executor, jobs=jobs, out_dir=out.resolve(), slurm=slurm_opts)
    runner = Runner(out, config, jobs=jobs, timeout_s=args.timeout, force=args.force,
                    settings=RunSettings(mpi_ranks=ranks), executor=executor,
                    progress=Progress(sys.stdout))
    for warning in runner.timeout_warnings(specs):
        print(f"workbench: warning: {warning}", flush=True)
    earlier = runner.earlier_runs(specs)
    out.mkdir(parents=True, exist_ok=True)
    mpi = f", {ranks} MPI ranks on {'/'.join(parallel)}" if ranks > 1 else ""
    print(f"workbench: {len(specs)} runs on {', '.join(e.name for e in engines)} -> {out} "
          f"({args.executor}, {jobs} at a time{mpi})", flush=True)
    if earlier:
        print(f"workbench: {out} holds {len(earlier)} runs of earlier commands; they are "
              "re-checked and kept in its summary and reports (a new --out starts afresh)",
              flush=True)

    def _terminate(signum, frame):  # SIGTERM (kill, a batch system) stops like Ctrl-C
        raise KeyboardInterrupt

    # restored on the way out: main() may run in a longer-lived process (a test, a notebook),
    # whose children would otherwise inherit an ignored Ctrl-C
    previous = signal.signal(signal.SIGTERM, _terminate), signal.getsignal(signal.SIGINT)
    try:
        summary = runner.run_all(specs + earlier)
    except KeyboardInterrupt:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C must not break this
        if runner.partial is not None:
            write_summary(out, runner.partial)
        print("\nworkbench: interrupted; finished runs are kept, running ones are marked "
              "interrupted; rerun the same command to resume", file=sys.stderr)
        return EXIT_RUN
    finally:
        signal.signal(signal.SIGTERM, previous[0])
        signal.signal(signal.SIGINT, previous[1])
    # The cross-engine and curve checks count for the exit status like the theory checks.
    summary = complete_summary(out, summary)
    path = write_summary(out, summary)
    _print_summary(summary)
    report = write_reports(out, summary, ["md", "json", "junit", "html"])
    print(f"summary: {path}")
    print(f"report: {report}")
    return exit_status(summary, specs)


def _print_summary(summary: dict[str, Any]) -> None:
    counts: dict[tuple, dict[str, int]] = {}
    for c in summary["checks"]:
        key = (c["case"], c["variant"], c["engine"])
        counts.setdefault(key, {}).setdefault(c["verdict"], 0)
        counts[key][c["verdict"]] += 1
    status = {(r["case"], r["variant"], r["engine"]): r["status"] for r in summary["runs"]}
    print(f"\n{'case':18s} {'variant':34s} {'engine':9s} {'status':12s} checks")
    for key, st in status.items():
        verdicts = ", ".join(f"{n} {v}" for v, n in sorted(counts.get(key, {}).items()))
        print(f"{key[0]:18s} {key[1][:34]:34s} {key[2]:9s} {st:12s} {verdicts}")
    fails = [c for c in summary["checks"] if c["verdict"] == "fail"]
    for c in fails:
        print(f"FAIL {c['case']} {c['variant']} {c['engine']} {c['observable']}: value "
              f"{c['value']} vs {c['reference_kind']} {c['reference']} "
              f"(rel error {c['rel_error']}, tolerance {c['tolerance']}) {c['reason']}")


def cmd_report(args) -> int:
    from comparisons.report import write_reports

    from .records import load_summary

    out = Path(args.dir)
    summary = load_summary(out)
    formats = args.format or ["html", "md", "json", "junit"]
    path = write_reports(out, summary, formats)
    print(f"report: {path}")
    return EXIT_OK


def cmd_compare(args) -> int:
    """BASE and NEW matched run by run (comparisons.compare); exit 1 when an observable moved
    beyond its tolerance."""
    from comparisons.compare import any_moved, compare_summaries, junit, markdown
    from own_solver import strict_json

    from .records import load_summary

    base, new = load_summary(Path(args.base)), load_summary(Path(args.new))
    rows = compare_summaries(base, new)
    for fmt in args.format or ["md"]:
        if fmt == "md":
            print(markdown(rows, args.base, args.new), end="")
        elif fmt == "json":
            print(json.dumps(strict_json.encode(rows, infinity="null"), indent=1, allow_nan=False))
        else:
            print(junit(rows), end="")
    return EXIT_FAIL if any_moved(rows) else EXIT_OK


def cmd_bench(args) -> int:
    from .bench import run_bench

    return run_bench(args, _config(args))


# --- main --------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="workbench", description="DEM cross-validation workbench")
    p.add_argument("--config", help="TOML file with engine locations (see README)")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    d = sub.add_parser("doctor", help="which engines are available, versions, capabilities")
    d.add_argument("--json", action="store_true")
    d.set_defaults(func=cmd_doctor)

    c = sub.add_parser("cases", help="the benchmark cases, their parameters and observables")
    c.add_argument("--json", action="store_true")
    c.set_defaults(func=cmd_cases)

    e = sub.add_parser("explain", help="theory, parameters and each engine's native parameters")
    e.add_argument("case")
    e.add_argument("--set", action="append", metavar="P=V")
    e.set_defaults(func=cmd_explain)

    r = sub.add_parser("render", help="print the generated engine input without running")
    r.add_argument("case")
    r.add_argument("--engine", required=True)
    r.add_argument("--set", action="append", metavar="P=V")
    r.set_defaults(func=cmd_render)

    run = sub.add_parser("run", help="run cases on engines and check them")
    run.add_argument("cases", nargs="*", metavar="CASE")
    run.add_argument("--suite", metavar="NAME", help="a named suite: default, chung-ooi")
    run.add_argument("--engine", action="append", metavar="E")
    run.add_argument("--set", action="append", metavar="P=V")
    run.add_argument("--sweep", action="append", metavar="P=V1,V2|P=start:stop:count")
    run.add_argument("--jobs", type=int, default=None, help="parallel runs (default: cores)")
    run.add_argument("--out", metavar="DIR")
    run.add_argument("--timeout", type=float, default=None, help="per-run timeout in seconds")
    run.add_argument("--force", action="store_true", help="redo finished runs")
    run.add_argument("--executor", choices=["local", "slurm"], default="local",
                     help="where runs execute: a local pool (default) or SLURM via submitit")
    run.add_argument("--slurm-partition", metavar="NAME", help="SLURM partition")
    run.add_argument("--slurm-time-min", type=int, default=60, metavar="MIN",
                     help="SLURM time limit per run, minutes (default 60)")
    run.add_argument("--slurm-cpus-per-task", type=int, metavar="N",
                     help="SLURM cpus per run (default: the MPI ranks)")
    run.add_argument("--mpi-ranks", type=int, default=1, metavar="N",
                     help="MPI ranks per run on the engines that run under MPI (default 1)")
    run.set_defaults(func=cmd_run)

    rep = sub.add_parser("report", help="write the reports of a results directory")
    rep.add_argument("dir")
    rep.add_argument("--format", action="append", choices=["html", "md", "json", "junit"])
    rep.set_defaults(func=cmd_report)

    cmp = sub.add_parser("compare", help="each observable's change from one results "
                         "directory to another, against the case's tolerance")
    cmp.add_argument("base", metavar="BASE")
    cmp.add_argument("new", metavar="NEW")
    cmp.add_argument("--format", action="append", choices=["md", "json", "junit"],
                     help="what to print (repeatable; default md)")
    cmp.set_defaults(func=cmd_compare)

    b = sub.add_parser("bench", help="throughput on the same settling scenario")
    b.add_argument("--engine", action="append", metavar="E")
    b.add_argument("--n-particles", action="append", type=int, metavar="N")
    b.add_argument("--steps", type=int, default=2000)
    b.add_argument("--json", action="store_true")
    b.set_defaults(func=cmd_bench)
    return p


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def main(argv: Sequence[str] | None = None) -> int:
    """Run a command; every failure ends in one line on stderr and an exit status, never a
    traceback: 2 bad input, 3 a run or the machine failed (a full disk, an unreadable file), or
    an internal error, whose traceback is kept in a file the line names."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        return args.func(args)
    except InputError as exc:
        print(f"workbench: bad input: {_one_line(exc)}", file=sys.stderr)
        return EXIT_INPUT
    except WorkbenchError as exc:
        print(f"workbench: {exc}", file=sys.stderr)
        return EXIT_RUN
    except KeyboardInterrupt:
        print("workbench: interrupted", file=sys.stderr)
        return EXIT_RUN
    except OSError as exc:  # the machine said no: ENOSPC, EROFS, EACCES on a results folder
        where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
        print(f"workbench: could not read or write a file{where}: "
              f"{exc.strerror or _one_line(exc)}; nothing more was done", file=sys.stderr)
        return EXIT_RUN
    except MemoryError:
        print("workbench: out of memory; the request is too large for this machine",
              file=sys.stderr)
        return EXIT_RUN
    except Exception as exc:  # a bug: say so in one line, keep the traceback as evidence
        import tempfile
        import traceback

        fd, path = tempfile.mkstemp(prefix="workbench-error-", suffix=".txt")
        with os.fdopen(fd, "w") as fh:
            fh.write(f"argv: {list(sys.argv if argv is None else argv)!r}\n")
            traceback.print_exc(file=fh)
        print(f"workbench: internal error {type(exc).__name__}: {_one_line(exc)} (a bug; the "
              f"traceback is in {path})", file=sys.stderr)
        return EXIT_RUN


if __name__ == "__main__":
    sys.exit(main())
