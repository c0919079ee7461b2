"""What the command line prints and the JUnit file's shape (issue 13, item 6): variant names in
full, one FAIL line per failing observable with formatted numbers, the reasons of unsupported
and not-comparable checks, every report path, a help text on every option, ``report --out``,
the executable in ``doctor``, JUnit classnames without dots and real times.

On the synthetic results of :mod:`synthetic_results` (no engine runs) and one run of the own
engine; the physics is the synthetic one (a Hertz impact, a 5 % too high force on one engine).
"""

from __future__ import annotations

import copy
import json
import os
import re
import sys
import xml.etree.ElementTree as ET
from collections import Counter
from pathlib import Path

import pytest
from synthetic_results import build_results

from comparisons.report import complete_summary, junit_xml
from comparisons.report_text import (
    MAX_VARIANTS,
    VARIANT_WIDTH,
    failure_lines,
    reason_lines,
    run_table,
    wrap_variant,
)
from comparisons.schema import validate_summary
from comparisons.summary_view import fmt_num, fmt_rel
from workbench import cli as workbench_cli
from workbench.engines import ENGINE_NAMES

LONG = ("damping_law=standard,density_kg_m3=3900.0,drop_height_m=0.05,gravity_m_s2=0.0,"
        "radius_m=0.0025,restitution=0.3,youngs_modulus_Pa=380000000000.0")


@pytest.fixture(scope="module")
def disagreeing(tmp_path_factory):
    """The synthetic results with yade's force 5 % high, completed like the reports do."""
    out = tmp_path_factory.mktemp("cli_output") / "results"
    return out, complete_summary(out, build_results(out, disagree=True))


def _main(argv, capsys):
    rc = workbench_cli.main(argv)
    captured = capsys.readouterr()
    return rc, captured.out, captured.err


def _renamed(summary, old, new):
    """The summary with variant ``old`` called ``new`` in its runs and checks."""
    s = copy.deepcopy(summary)
    for row in s["runs"] + s["checks"]:
        if row["variant"] == old:
            row["variant"] = new
    return s


# --- the run table ------------------------------------------------------------------------
def test_the_run_table_shows_every_variant_name_in_full_in_aligned_columns(disagreeing):
    _, summary = disagreeing
    s = _renamed(_renamed(summary, "restitution=0.2", "damping_law=standard,restitution=0.3"),
                 "restitution=0.5", LONG)
    lines = run_table(s)
    text = "\n".join(lines)
    assert "damping_law=standard,restitution=0.3 " in text  # not cut at 34 characters
    # the long name wraps at its commas and reads back whole from its lines
    column = lines[1].index("variant")
    start = next(k for k, ln in enumerate(lines) if ln[column:].startswith(LONG[:40]))
    pieces = [lines[start][column:].split()[0]]
    for ln in lines[start + 1:]:
        if ln[:column].strip():
            break
        pieces.append(ln[column:].strip())
    assert "".join(pieces) == LONG and len(pieces) > 1
    # every row starts its engine and status columns where the header does
    header = lines[1]
    rows = [ln for ln in lines[2:] if ln[:column].strip()]
    assert len(rows) == len(s["runs"])
    for name in ("engine", "status"):
        at = header.index(name)
        for ln in rows:
            assert ln[at - 1] == " " and ln[at] != " ", (name, ln)
    lammps = next(ln for ln in rows if " unsupported " in ln)
    n = len([c for c in s["checks"] if c["engine"] == "lammps"])
    assert n and lammps.endswith(f" {n} unsupported")


@pytest.mark.parametrize("name, width", [(LONG, VARIANT_WIDTH), (LONG, 20), ("default", 3),
                                         ("a=1,b=2", 60), ("x=" + "9" * 70 + ",y=1", 40)])
def test_wrapping_a_variant_name_breaks_after_commas_and_never_cuts(name, width):
    lines = wrap_variant(name, width)
    assert "".join(lines) == name
    for ln in lines[:-1]:
        assert ln.endswith(",")
    items = name.split(",")
    for ln in lines:  # a line over the width is a single item that is itself over it
        assert len(ln) <= width or len(ln.rstrip(",").split(",")) == 1
    assert len(lines) == 1 or len(name) > width
    assert len(lines) <= len(items)


# --- FAIL lines ---------------------------------------------------------------------------
def test_one_fail_line_per_failing_observable_with_formatted_numbers(disagreeing):
    _, summary = disagreeing
    fails = [c for c in summary["checks"] if c["verdict"] == "fail"]
    keys = list(dict.fromkeys((c["case"], c["variant"], c["engine"], c["observable"])
                              for c in fails))
    lines = failure_lines(summary)
    assert len(lines) == len(keys) and len(fails) > len(keys)  # several references grouped
    for line, key in zip(lines, keys, strict=True):
        assert line.startswith("FAIL " + " ".join(key) + (": " if "curve:" in key[3] else " = "))
        assert not re.search(r"\d\.\d{7,}", line), line  # no 16-digit floats
    line = next(ln for ln in lines
                if ln.startswith("FAIL elastic_impact default yade max_normal_force_N "))
    rows = [c for c in fails if (c["engine"], c["observable"]) == ("yade", "max_normal_force_N")]
    assert {c["reference_kind"] for c in rows} == {"theory", "engine:own", "engine:liggghts"}
    assert f" = {fmt_num(rows[0]['value'])}:" in line
    for c in rows:  # the synthetic force is 5 % high against theory and both engines
        assert c["rel_error"] == pytest.approx(0.05, rel=2e-3)
        assert fmt_rel(c["rel_error"]) in line and line.count(c["reference_kind"]) == 1
    # own and liggghts agree exactly, so their two references share one text
    assert "vs engine:own, engine:liggghts " in line
    assert line.count("tolerance") == 2 and "above the tolerance" not in line


def test_a_fail_without_numbers_shows_its_reason_once():
    row = {"case": "elastic_impact", "variant": "dt_fraction=1.5,force_dt=true",
           "engine": "own", "observable": "stability", "value": "ok", "reference": "unstable",
           "reference_kind": "theory", "abs_error": None, "rel_error": None,
           "tolerance": None, "tolerance_kind": "abs", "verdict": "fail",
           "reason": "dt above the critical time step should blow up; run status was ok"}
    (line,) = failure_lines({"runs": [], "checks": [row]})
    assert line == ("FAIL elastic_impact dt_fraction=1.5,force_dt=true own stability = ok: "
                    "vs theory unstable: dt above the critical time step should blow up; run "
                    "status was ok")


# --- reasons ------------------------------------------------------------------------------
def test_unsupported_and_not_comparable_reasons_are_listed_once_with_counts(disagreeing):
    _, summary = disagreeing
    lines = reason_lines(summary)
    text = "\n".join(lines)
    assert lines[0].startswith("Reasons for unsupported (1 run, ")
    wall = [ln for ln in lines if ln.startswith("  no wall material of that kind — ")]
    assert wall == ["  no wall material of that kind — 1 run, 4 checks: elastic_impact on "
                    "lammps (default)"]
    reasons = Counter(c["reason"] for c in summary["checks"]
                      if c["verdict"] in ("unsupported", "not-comparable"))
    for reason, n in reasons.items():
        (ln,) = [ln for ln in lines if ln.startswith(f"  {reason} — ")]
        assert f"{n} check{'s' if n > 1 else ''}" in ln
    assert "Reasons for not-comparable (" in text
    assert "YADE bonds do not break by bending moment — 1 check: bonded_beam_break on yade" \
        in text


def test_long_lists_of_variants_are_cut_and_counted():
    rows = [{"case": "restitution_drop", "variant": f"restitution={k / 10!r}", "engine": e,
             "observable": "restitution_measured", "verdict": "not-comparable",
             "reason": "outside the validity of the closed form"}
            for e in ("one", "two") for k in range(1, 11)]
    (head, line) = reason_lines({"runs": [], "checks": rows})
    assert head == "Reasons for not-comparable (20 checks):"
    assert line.count("(restitution=0.1, restitution=0.2, restitution=0.3 and ") == 2
    assert line.count(f"and {10 - MAX_VARIANTS} more variants") == 2
    assert "restitution=0.5" not in line
    assert "restitution_drop on one (" in line and "restitution_drop on two (" in line


# --- JUnit ----------------------------------------------------------------------------------
def test_junit_classnames_have_no_dots_and_times_are_the_runs_wall_times(disagreeing):
    _, summary = disagreeing
    s = copy.deepcopy(summary)
    for k, run in enumerate(s["runs"]):
        run["wall_s"] = 0.25 * (k + 1)  # distinct, so a wrong run's time shows
    root = ET.fromstring(junit_xml(s))
    cases = root.findall("./testsuite/testcase")
    assert len(cases) == len(s["checks"])
    for tc in cases:
        assert "." not in tc.get("classname"), tc.get("classname")
    names = [(tc.get("classname"), tc.get("name")) for tc in cases]
    assert len(set(names)) == len(names)
    swept = [n for cn, n in names if cn == "restitution_drop/own"]
    assert "restitution=0.2: restitution_measured vs theory" in swept
    # each run's testcases add up to its wall time
    time_of = {(tc.get("classname"), tc.get("name")): float(tc.get("time")) for tc in cases}
    per_run = Counter()
    for c in s["checks"]:
        key = (f"{c['case']}/{c['engine']}",
               f"{c['variant']}: {c['observable']} vs {c['reference_kind']}")
        per_run[(c["case"], c["variant"], c["engine"])] += time_of.pop(key)
    assert not time_of  # every testcase is one check
    for run in s["runs"]:
        key = (run["case"], run["variant"], run["engine"])
        assert per_run[key] == pytest.approx(run["wall_s"], abs=1e-5 * len(cases)), key
    for suite in root.findall("testsuite"):
        runs = [r["wall_s"] for r in s["runs"] if r["case"] == suite.get("name")]
        assert float(suite.get("time")) == pytest.approx(sum(runs), abs=1e-6)
        assert re.fullmatch(r"\d+\.\d{6}", suite.get("time"))
    assert float(root.get("time")) == pytest.approx(sum(r["wall_s"] for r in s["runs"]),
                                                    abs=1e-6)


def test_a_check_without_a_run_or_wall_time_takes_no_time():
    row = {"case": "c", "variant": "a.b=1.5", "engine": "e", "observable": "x", "value": 1.0,
           "reference": 1.0, "reference_kind": "theory", "abs_error": 0.0, "rel_error": 0.0,
           "tolerance": 0.01, "tolerance_kind": "rel", "verdict": "pass", "reason": ""}
    run = {"case": "c", "variant": "a.b=1.5", "engine": "e", "status": "unsupported",
           "wall_s": None}
    for runs in ([], [run]):
        root = ET.fromstring(junit_xml({"runs": runs, "checks": [row]}))
        tc = root.find("./testsuite/testcase")
        assert tc.get("time") == "0.000000" and root.get("time") == "0.000000"
        assert tc.get("classname") == "c/e" and tc.get("name") == "a.b=1.5: x vs theory"


# --- report --out ---------------------------------------------------------------------------
def test_report_out_writes_into_another_folder_whose_run_links_resolve(results, tmp_path,
                                                                       capsys):
    src, _ = results
    before = sorted(p.name for p in src.iterdir())
    text_before = (src / "summary.json").read_text()
    dest = tmp_path / "elsewhere" / "reports"
    rc, out, err = _main(["report", str(src), "--out", str(dest)], capsys)
    assert rc == 0, err
    assert out.splitlines() == [f"summary: {dest / 'summary.json'}",
                                f"markdown: {dest / 'report.md'}",
                                f"junit: {dest / 'junit.xml'}",
                                f"report: {dest / 'report.html'}"]
    assert sorted(p.name for p in src.iterdir()) == before  # DIR untouched
    assert (src / "summary.json").read_text() == text_before
    html = (dest / "report.html").read_text()
    links = re.findall(r'<a href="([^"]*runs/[^"]+)"', html)
    assert links and all((dest / link).is_dir() for link in links), links
    written = json.loads((dest / "summary.json").read_text())
    validate_summary(written)
    # the curve checks need the run tables: found from the new folder as from DIR
    curve = [c for c in written["checks"] if c["observable"].startswith("curve:")]
    original = complete_summary(src, json.loads(text_before))
    assert Counter(c["verdict"] for c in curve) == Counter(
        c["verdict"] for c in original["checks"] if c["observable"].startswith("curve:"))
    assert any(c["verdict"] == "pass" for c in curve)
    rc, out, err = _main(["report", str(dest), "--format", "md"], capsys)
    assert rc == 0 and out.splitlines() == [f"report: {dest / 'report.md'}"], err


def _a_file(tmp_path):
    (tmp_path / "a-file").write_text("x")
    return tmp_path / "a-file"


def _under_a_file(tmp_path):
    return _a_file(tmp_path) / "reports"


def _under_proc(tmp_path):
    return Path("/proc/self/reports")


def _unwritable(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    return locked / "reports"


@pytest.mark.parametrize("make, why", [
    (_a_file, "existing file"),
    (_under_a_file, "not writable"),
    (_under_proc, "/proc/self"),
    pytest.param(_unwritable, "not writable", marks=pytest.mark.skipif(
        os.geteuid() == 0, reason="root may write into any folder")),
])
def test_a_bad_report_out_is_bad_input_and_writes_nothing(results, tmp_path, capsys, make, why):
    src, _ = results
    before = {p.name: p.stat().st_mtime_ns for p in src.iterdir()}
    target = make(tmp_path)
    rc, out, err = _main(["report", str(src), "--out", str(target)], capsys)
    assert rc == 2 and out == ""
    assert err.startswith("workbench: bad input: --out") and why in err, err
    assert {p.name: p.stat().st_mtime_ns for p in src.iterdir()} == before
    assert not list(tmp_path.rglob("*.html")) and not list(tmp_path.rglob("junit.xml"))


# --- help and doctor ------------------------------------------------------------------------
def test_every_option_of_every_command_has_a_help_text():
    parser = workbench_cli.build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    missing = [f"{cmd} {a.dest}" for cmd, p in [("workbench", parser), *sub.choices.items()]
               for a in p._actions if a.dest not in ("help", "command") and not a.help]
    assert not missing
    engine_help = {cmd: next(a.help for a in p._actions if a.dest == "engine")
                   for cmd, p in sub.choices.items() if cmd in ("render", "run", "bench")}
    for text in engine_help.values():
        assert all(name in text for name in ENGINE_NAMES)
    run = {a.dest: a.help for a in sub.choices["run"]._actions}
    assert "restitution=0.1:0.9:5" in run["sweep"] and "restitution=0.5" in run["set"]
    assert "created if missing" in run["out"]


def test_run_help_prints_the_examples(cli):
    proc = cli("run", "--help")
    assert proc.returncode == 0, proc.stderr
    text = " ".join(proc.stdout.split())
    assert "--sweep restitution=0.2,0.5,0.8" in text and "one of default, chung-ooi" in text


def test_text_doctor_shows_each_executable_and_the_reason_of_a_missing_one(cli, tmp_path):
    cfg = tmp_path / "workbench.toml"
    cfg.write_text('[engines.lammps]\nexecutable = "/nonexistent/lmp"\n')
    empty = tmp_path / "bin"
    empty.mkdir()
    proc = cli("--config", str(cfg), "doctor", cwd=tmp_path, env={"PATH": str(empty)})
    assert proc.returncode == 0, proc.stderr
    blocks = {}
    for line in proc.stdout.splitlines():
        if not line.startswith(" "):
            name = line.split()[0]
        blocks.setdefault(name, []).append(line.strip())
    assert list(blocks) == list(ENGINE_NAMES)
    assert blocks["own"][1] == f"executable: {sys.executable}"
    assert "executable: /nonexistent/lmp (unusable)" in blocks["lammps"]
    assert any(ln.startswith("reason: ") and str(cfg) in ln for ln in blocks["lammps"])
    missing = [n for n, b in blocks.items() if "MISSING" in b[0] and n != "lammps"]
    assert missing  # an empty PATH finds no external engine
    for name in missing:
        assert "executable: none found" in blocks[name]
        assert any(ln.startswith("reason: ") and "not found on PATH" in ln
                   for ln in blocks[name])


# --- a real run ---------------------------------------------------------------------------
def test_a_run_prints_its_variant_in_full(tmp_path, capsys):
    out = tmp_path / "results"
    rc, text, err = _main(["run", "restitution_drop", "--engine", "own", "--set",
                           "damping_law=standard", "--set", "restitution=0.3", "--out",
                           str(out)], capsys)
    assert rc == 0, err
    rows = [ln for ln in text.splitlines() if ln.startswith("restitution_drop ")]
    assert len(rows) == 1
    assert rows[0].split()[:4] == ["restitution_drop", "damping_law=standard,restitution=0.3",
                                   "own", "ok"]
    assert text.splitlines()[-1] == f"report: {out / 'report.html'}"
    assert "FAIL" not in text and "Reasons for" not in text  # it passes, nothing to explain
