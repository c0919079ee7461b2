"""The ``workbench`` command line (DESIGN.md contract).

Exit codes, first that applies: 2 bad input (nothing run); 3 some run errored, timed out, was
interrupted or went unstable where the variant did not expect it; 1 some check failed; 0 otherwise.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .engines import ENGINE_NAMES, all_engines, check_engine_name, get_engine
from .errors import InputError, WorkbenchError
from .profile import Config, load_config
from .suite import default_suite

EXIT_OK, EXIT_FAIL, EXIT_INPUT, EXIT_RUN = 0, 1, 2, 3


class _Parser(argparse.ArgumentParser):
    """argparse exits with 2 on bad usage already; keep its message but name the command."""


def parse_assignment(text: str, option: str = "--set") -> tuple[str, str]:
    name, sep, value = text.partition("=")
    if not sep or not name.strip() or not value.strip():
        raise InputError(option, text, "NAME=VALUE, e.g. restitution=0.5")
    return name.strip(), value.strip()


def parse_sweep(text: str) -> tuple[str, list[str]]:
    """``P=V1,V2,...`` or ``P=start:stop:count`` (count values, both ends included)."""
    name, value = parse_assignment(text, "--sweep")
    if ":" in value:
        parts = value.split(":")
        if len(parts) != 3:
            raise InputError("--sweep", text, "NAME=start:stop:count, e.g. restitution=0.1:1:10")
        try:
            start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
        except ValueError as exc:
            raise InputError("--sweep", text, "numbers start, stop and an integer count") from exc
        if count < 2:
            raise InputError("--sweep count", count, "an integer >= 2")
        step = (stop - start) / (count - 1)
        values = [repr(start + k * step) if k < count - 1 else repr(stop) for k in range(count)]
        return name, values
    values = [v.strip() for v in value.split(",")]
    if any(not v for v in values):
        raise InputError("--sweep", text, "NAME=V1,V2,... with no empty value")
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
        out[name] = value
    return out


def cmd_explain(args) -> int:
    from .cases import get_case
    from .timestep import critical_time_step

    case = get_case(args.case)
    params = case.resolve(_sets(args))
    scenario = case.build(params)
    est = critical_time_step(scenario)
    print(f"# {case.name}: {case.description}\n")
    print(case.explain(params) if hasattr(case, "explain") else "")
    print("## Parameters")
    for name, value in params.items():
        print(f"  {name} = {value}")
    print("\n## Theory")
    for obs, ref in case.theory(params).items():
        note = "" if ref.valid else f"  (not comparable: {ref.reason})"
        print(f"  {obs} = {ref.value!r}{note}")
    print(f"\n## Time step\n  dt = {scenario.dt_s:.6g} s, dt_crit = {est.dt_crit_s:.6g} s "
          f"(limited by {est.limited_by}), Rayleigh time = {est.rayleigh_s:.6g} s, "
          f"{scenario.n_steps} steps")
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
        engines = []
        for name in args.engine:
            engine = get_engine(check_engine_name(name), config)
            if not engine.available():
                raise InputError("--engine", name, "an available engine (see workbench doctor)",
                                 engine.availability().reason)
            engines.append(engine)
        return engines
    return [e for e in all_engines(config) if e.available()]


def cmd_run(args) -> int:
    from comparisons.report import complete_summary, write_reports

    from .runner import Runner, exit_status, plan, write_summary

    config = _config(args)
    engines = _select_engines(args, config)
    sets = _sets(args)
    sweeps = [parse_sweep(s) for s in args.sweep or []]
    if args.cases:
        specs = plan(args.cases, engines, _variants_factory(sets, sweeps))
    else:
        if sets or sweeps:
            raise InputError("--set/--sweep", "(no CASE)", "name a CASE to set parameters of")
        specs = []
        for case_name, variant_list in default_suite():
            specs += plan([case_name], engines, lambda case, vl=variant_list: vl)
    out = Path(args.out or f"results/run-{time.strftime('%Y%m%d-%H%M%S')}")
    out.mkdir(parents=True, exist_ok=True)
    print(f"workbench: {len(specs)} runs on {', '.join(e.name for e in engines)} -> {out}")
    runner = Runner(out, config, jobs=args.jobs, timeout_s=args.timeout, force=args.force,
                    progress=lambda m: print(m, flush=True))
    try:
        summary = runner.run_all(specs)
    except KeyboardInterrupt:
        print("workbench: interrupted; finished runs are kept, rerun the same command to "
              "resume", file=sys.stderr)
        return EXIT_RUN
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

    from .runner import load_summary

    out = Path(args.dir)
    summary = load_summary(out)
    formats = args.format or ["html", "md", "json", "junit"]
    path = write_reports(out, summary, formats)
    print(f"report: {path}")
    return EXIT_OK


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
    run.add_argument("--engine", action="append", metavar="E")
    run.add_argument("--set", action="append", metavar="P=V")
    run.add_argument("--sweep", action="append", metavar="P=V1,V2|P=start:stop:count")
    run.add_argument("--jobs", type=int, default=None, help="parallel runs (default: cores)")
    run.add_argument("--out", metavar="DIR")
    run.add_argument("--timeout", type=float, default=None, help="per-run timeout in seconds")
    run.add_argument("--force", action="store_true", help="redo finished runs")
    run.set_defaults(func=cmd_run)

    rep = sub.add_parser("report", help="write the reports of a results directory")
    rep.add_argument("dir")
    rep.add_argument("--format", action="append", choices=["html", "md", "json", "junit"])
    rep.set_defaults(func=cmd_report)

    b = sub.add_parser("bench", help="throughput on the same settling scenario")
    b.add_argument("--engine", action="append", metavar="E")
    b.add_argument("--n-particles", action="append", type=int, metavar="N")
    b.add_argument("--steps", type=int, default=2000)
    b.add_argument("--json", action="store_true")
    b.set_defaults(func=cmd_bench)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "jobs", 1) is None:
        import os

        args.jobs = os.cpu_count() or 1
    try:
        return args.func(args)
    except InputError as exc:
        print(f"workbench: bad input: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except WorkbenchError as exc:
        print(f"workbench: {exc}", file=sys.stderr)
        return EXIT_RUN


if __name__ == "__main__":
    sys.exit(main())
