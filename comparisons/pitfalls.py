"""The pitfalls table: each naive input's error beside the faithful one's, with the reason.

A case declares its pitfalls (summary ``cases[].pitfalls``: a faithful and a naive variant and
the observables the pitfall moves). For each pitfall, engine and observable the row holds the
faithful variant's theory reference (what the physical words mean), the faithful run's value and
error, the naive run's value and error against the *same* reference, and why the naive input is
off: the pitfall's reason and what the engine's own naive input changed (the run's native
parameter ``naive_translation``). A naive run that blew up has no value; its row says so.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from .checks import relative_difference
from .declarations import declarations_of
from .pairwise import finite_number
from .summary_view import fmt_num

#: A naive input "is off" when its error exceeds this or the faithful check's tolerance.
OFF_THRESHOLD = 0.01
#: The native parameter a naive run reports what its input changed in (the adapters write it:
#: workbench.engines.naive).
NAIVE_NOTE_KEY = "naive_translation"


def _theory_checks(checks: Sequence[Mapping[str, Any]]) -> dict[tuple, dict[str, Mapping]]:
    """(case, variant, observable) -> {engine: its theory check}, built once per table."""
    out: dict[tuple, dict[str, Mapping]] = {}
    for c in checks:
        if c["reference_kind"] == "theory":
            out.setdefault((c["case"], c["variant"], c["observable"]), {}).setdefault(
                c["engine"], c)
    return out


def _theory(index: Mapping[tuple, Mapping[str, Mapping]], case: str, variant: str, engine: str,
            observable: str) -> Mapping[str, Any]:
    """The theory check of (case, variant, engine, observable), else any engine's (the theory
    of a variant does not depend on the engine), else {}."""
    by_engine = index.get((case, variant, observable), {})
    return by_engine.get(engine) or next(iter(by_engine.values()), {})


def _error(value: float | None, reference: float | None) -> float | None:
    """The signed relative error the table shows, None without a value or a non-zero
    reference."""
    if value is None or reference is None or reference == 0.0:
        return None
    return relative_difference(value, reference)


def pitfall_rows(summary: Mapping[str, Any]) -> list[dict[str, Any]]:
    """One row per (case, pitfall, engine, observable) of the summary's declared pitfalls."""
    runs = {(r["case"], r["variant"], r["engine"]): r for r in summary.get("runs", [])}
    engines = list(dict.fromkeys(r["engine"] for r in summary.get("runs", [])))
    theory = _theory_checks(summary.get("checks", []))
    rows = []
    for case, decl in declarations_of(summary).items():
        for pit in decl.pitfalls:
            for engine in engines:
                faithful = runs.get((case, pit.faithful_variant, engine))
                naive = runs.get((case, pit.naive_variant, engine))
                if faithful is None and naive is None:
                    continue
                note = ((naive or {}).get("native_parameters") or {}).get(NAIVE_NOTE_KEY, "")
                for obs in pit.observables:
                    th = _theory(theory, case, pit.faithful_variant, engine, obs)
                    ref = finite_number(th.get("reference"))
                    tol = finite_number(th.get("tolerance"))
                    f_val = _value(faithful, obs)
                    n_val = _value(naive, obs)
                    n_err = _error(n_val, ref)
                    rows.append({
                        "case": case, "pitfall": pit.name, "title": pit.title,
                        "engine": engine, "observable": obs, "reference": ref,
                        "faithful_variant": pit.faithful_variant,
                        "naive_variant": pit.naive_variant,
                        "faithful_status": (faithful or {}).get("status", "not run"),
                        "faithful_verdict": th.get("verdict") if th.get("engine") == engine
                        else None,
                        "faithful_value": f_val, "faithful_error": _error(f_val, ref),
                        "naive_status": (naive or {}).get("status", "not run"),
                        "naive_value": n_val, "naive_error": n_err,
                        "tolerance": tol, "tolerance_kind": th.get("tolerance_kind"),
                        "off": _is_off(naive, n_err, n_val, ref, tol,
                                       th.get("tolerance_kind")),
                        "reason": pit.reason, "engine_note": note,
                    })
    return rows


def _value(run: Mapping[str, Any] | None, obs: str) -> float | None:
    if run is None or run.get("status") != "ok":
        return None
    return finite_number((run.get("observables") or {}).get(obs))


def _is_off(naive: Mapping[str, Any] | None, error: float | None, value: float | None,
            reference: float | None, tol: float | None, tol_kind: str | None) -> bool:
    """The naive input missed the physics: its relative ``error`` more than 1 % and beyond the
    faithful check's tolerance (relative, or absolute in the observable's unit), or a run that
    blew up (unstable)."""
    if naive is None:
        return False
    if naive.get("status") == "unstable":
        return True
    if error is None:
        return False
    if tol_kind == "abs":
        return abs(error) > OFF_THRESHOLD and abs(value - reference) > (tol or 0.0)
    return abs(error) > max(OFF_THRESHOLD, tol or 0.0)


def pitfall_summary(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Which (pitfall, engine) pairs are off, how many pitfalls and engines that makes, and
    whether every faithful run's theory checks of the pitfall observables passed."""
    off = sorted({(r["case"], r["pitfall"], r["engine"]) for r in rows if r["off"]})
    pitfalls = sorted({(c, p) for c, p, _ in off})
    engines = sorted({e for _, _, e in off})
    faithful_ok = all(r["faithful_verdict"] in ("pass", None) for r in rows)
    return {"off": off, "n_pitfalls_off": len(pitfalls), "n_engines_off": len(engines),
            "engines_off": engines, "faithful_pass": faithful_ok}


def pitfall_status_text(row: Mapping[str, Any]) -> str:
    """The naive run's outcome in a few words: its error, or what happened to the run."""
    if row["naive_status"] == "unstable":
        return "blew up (unstable)"
    if row["naive_status"] != "ok":
        return row["naive_status"]
    err = row["naive_error"]
    return "—" if err is None else f"{err:+.2%}".replace("%", " %")


def _pct(x: float | None) -> str:
    return "—" if x is None else f"{x:+.3%}".replace("%", " %")


def _lead(rows: Sequence[Mapping[str, Any]]) -> str:
    overview = pitfall_summary(rows)
    off = (f"{overview['n_pitfalls_off']} pitfalls put {len(overview['off'])} (pitfall, engine) "
           f"runs off the physics (beyond {OFF_THRESHOLD:.0%} and the tolerance, or a blow-up) "
           f"on {overview['n_engines_off']} engines ({', '.join(overview['engines_off'])})"
           if overview["off"] else "no naive input is off the physics")
    return (f"Naive inputs beside faithful ones: {off}; "
            + ("every faithful run passes. " if overview["faithful_pass"]
               else "a faithful run does not pass. ")
            + "Errors are against the faithful variant's theory reference; a naive deviation "
            "is the result, not a failure.")


def pitfalls_lead(rows: Sequence[Mapping[str, Any]]) -> str:
    """The pitfalls section's first sentence (:func:`pitfall_rows`), or '' without rows."""
    return _lead(rows) if rows else ""


def pitfalls_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """The report's pitfalls section (Markdown) of :func:`pitfall_rows`, or '' without
    rows."""
    if not rows:
        return ""
    lines = ["## Pitfalls", "", _lead(rows), ""]
    for (case, _name), group in _by_pitfall(rows).items():
        first = group[0]
        lines += [f"### {first['title']} ({case})", "", first["reason"], "",
                  "| case | engine | observable | reference | faithful | naive | off | what the "
                  "naive input did |", "|---|---|---|---|---|---|---|---|"]
        for r in group:
            lines.append(f"| {case} | {r['engine']} | {r['observable']} | "
                         f"{fmt_num(r['reference'])} | {_pct(r['faithful_error'])} | "
                         f"{pitfall_status_text(r)} | {'**yes**' if r['off'] else 'no'} | "
                         f"{r['engine_note'] or '(the scenario as the pitfall sets it)'} |")
        lines.append("")
    return "\n".join(lines) + "\n"


def _by_pitfall(rows: Sequence[Mapping[str, Any]]) -> dict[tuple[str, str], list]:
    out: dict[tuple[str, str], list] = {}
    for r in rows:
        out.setdefault((r["case"], r["pitfall"]), []).append(r)
    return out


def pitfall_groups(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The pitfalls section's data for the HTML page (:func:`pitfall_rows`): per pitfall its
    title, case, reason and rows with their numbers as text."""
    groups = []
    for (case, name), group in _by_pitfall(rows).items():
        groups.append({"case": case, "name": name, "title": group[0]["title"],
                       "reason": group[0]["reason"],
                       "rows": [{"engine": r["engine"], "observable": r["observable"],
                                 "reference": fmt_num(r["reference"]),
                                 "faithful": _pct(r["faithful_error"]),
                                 "naive": pitfall_status_text(r), "off": r["off"],
                                 "grade": ("beyond" if r["off"] else "good")
                                 if r["naive_status"] in ("ok", "unstable") else "none",
                                 "note": r["engine_note"]} for r in group]})
    return groups
