"""The Python API (docs/api.md): ``workbench.run`` and ``workbench.load`` give the results
folder ``workbench run`` gives, its runs and checks as DataFrames with summary.json's columns
and values; typed parameter values are the same variants (same run key) as the command line's
text; bad input raises InputError naming the field and writes nothing; ``write_report`` writes
the reports. Real runs on the own engine (about a second each)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

import workbench
from comparisons.checks import CHECK_FIELDS
from comparisons.schema import load_schema, validate_summary
from workbench import cli
from workbench.cases import get_case
from workbench.errors import InputError

CASE = "elastic_impact"
ENGINE = "own"
RUN_FIELDS = load_schema()["$defs"]["run"]["required"]


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """Two sphere-on-wall impacts on own, through the API."""
    out = tmp_path_factory.mktemp("api") / "out"
    res = workbench.run(CASE, engines=ENGINE, params={"geometry": "sphere_wall"},
                        sweep={"velocity_m_s": [1.0, 3]}, out=out)
    return res


def _same(a, b) -> bool:
    """Equal, a JSON null and a pandas NaN/None being the same missing value."""
    missing = lambda v: v is None or (isinstance(v, float) and math.isnan(v))  # noqa: E731
    if missing(a) or missing(b):
        return missing(a) and missing(b)
    return a == b


def test_run_gives_dataframes_with_the_columns_and_values_of_summary_json(results):
    written = json.loads((results.out / "summary.json").read_text())
    validate_summary(written)
    assert results.summary == written
    runs, checks = results.runs, results.checks
    assert isinstance(runs, pd.DataFrame) and isinstance(checks, pd.DataFrame)
    assert list(runs.columns[:len(RUN_FIELDS)]) == RUN_FIELDS
    assert set(runs.columns) == {k for r in written["runs"] for k in r}
    assert list(checks.columns[:len(CHECK_FIELDS)]) == list(CHECK_FIELDS)
    assert set(checks.columns) == {k for c in written["checks"] for k in c}
    assert len(runs) == len(written["runs"]) == 2
    assert len(checks) == len(written["checks"]) > 0
    for frame, rows in ((runs, written["runs"]), (checks, written["checks"])):
        for i, row in enumerate(rows):
            for column in frame.columns:
                assert _same(frame.iloc[i][column], row.get(column)), (i, column)
    assert isinstance(runs.loc[0, "params"], dict) and isinstance(runs.loc[0, "observables"],
                                                                  dict)
    assert sorted(runs["variant"]) == ["geometry=sphere_wall,velocity_m_s=1.0",
                                       "geometry=sphere_wall,velocity_m_s=3.0"]
    # the exit status is the command line's rule over these runs and checks
    failed = (checks["verdict"] == "fail").any()
    assert results.exit_status == (1 if failed else 0)
    assert (runs["status"] == "ok").all()


def test_observables_and_params_spread_one_column_each(results):
    obs = results.observables()
    names = [o.name for o in get_case(CASE).observables]
    assert list(obs.columns) == ["case", "variant", "engine", "status", *names]
    for i, run in enumerate(results.summary["runs"]):
        for name in names:
            assert _same(obs.loc[i, name], run["observables"][name])
    # a harder impact is shorter (Hertz: t_c ~ v^(-1/5)), from the spread table
    by_speed = obs.set_index("variant")["contact_time_s"]
    ratio = (by_speed["geometry=sphere_wall,velocity_m_s=3.0"]
             / by_speed["geometry=sphere_wall,velocity_m_s=1.0"])
    assert ratio == pytest.approx(3 ** -0.2, rel=0.02)
    params = results.params(CASE)
    assert params.loc[0, "wall_youngs_modulus_Pa"] == math.inf  # "inf" in the JSON
    assert params.loc[0, "normal_stiffness_N_m"] is None  # auto
    assert set(params["velocity_m_s"]) == {1.0, 3.0}
    assert (params["geometry"] == "sphere_wall").all()
    with pytest.raises(InputError) as err:
        results.observables("friction_slope")
    assert err.value.field == "case" and CASE in str(err.value)


def test_load_reads_the_folder_the_same_way(results):
    again = workbench.load(results.out)
    assert isinstance(again, workbench.Results)
    assert again.summary == results.summary
    assert again.out == results.out and again.exit_status == results.exit_status
    pd.testing.assert_frame_equal(again.runs, results.runs)
    pd.testing.assert_frame_equal(again.checks, results.checks)
    pd.testing.assert_frame_equal(again.observables(), results.observables())


def test_typed_values_are_the_variant_and_run_key_the_command_line_gives(tmp_path, capsys):
    """Floats, an int for a float and a bool parse as their --set text does."""
    typed = workbench.run(CASE, ENGINE, params={"geometry": "sphere_wall", "velocity_m_s": 2,
                                                "restitution": 0.9,
                                                "tangential_damping": False},
                          out=tmp_path / "api")
    assert capsys.readouterr().out == "", "progress=False prints nothing"
    rc = cli.main(["run", CASE, "--engine", ENGINE, "--set", "geometry=sphere_wall",
                   "--set", "velocity_m_s=2", "--set", "restitution=0.9",
                   "--set", "tangential_damping=false", "--out", str(tmp_path / "cli")])
    capsys.readouterr()
    text = workbench.load(tmp_path / "cli")
    assert rc == typed.exit_status
    (a,), (b,) = typed.summary["runs"], text.summary["runs"]
    assert a["variant"] == b["variant"] == ("geometry=sphere_wall,restitution=0.9,"
                                            "tangential_damping=false,velocity_m_s=2.0")
    assert a["key"] == b["key"]
    assert Path(a["run_dir"]).name == Path(b["run_dir"]).name
    assert a["params"] == b["params"]


def test_a_rerun_into_the_folder_reuses_its_runs_and_progress_prints_them(results, capsys):
    again = workbench.run(CASE, ENGINE, params={"geometry": "sphere_wall"},
                          sweep={"velocity_m_s": ["1.0", 3.0]}, out=results.out, report=False,
                          progress=True)
    lines = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("[")]
    assert len(lines) == 2 and all(ln.endswith("ok (reused)") for ln in lines), lines
    assert [r["key"] for r in again.summary["runs"]] == [r["key"] for r in results.summary["runs"]]
    assert again.exit_status == results.exit_status


def test_an_expected_blow_up_is_exit_status_0_in_run_and_in_load(tmp_path):
    res = workbench.run(CASE, ENGINE, params={"geometry": "sphere_wall", "dt_fraction": 1.5,
                                              "force_dt": True}, out=tmp_path / "o")
    assert list(res.runs["status"]) == ["unstable"]
    stability = res.checks[res.checks["observable"] == "stability"]
    assert list(stability["verdict"]) == ["pass"]
    assert res.exit_status == 0
    assert workbench.load(tmp_path / "o").exit_status == 0


BAD = [
    ("param-range", dict(params={"restitution": 1.5}), "restitution", "(0, 1]"),
    ("param-bool-for-a-number", dict(params={"restitution": True}), "restitution", "(0, 1]"),
    ("param-number-for-a-bool", dict(params={"force_dt": 1}), "force_dt", "true|false"),
    ("param-unknown", dict(params={"radius": 0.01}), "radius", "did you mean 'radius_m'"),
    ("params-not-a-dict", dict(params=[("restitution", 0.5)]), "params", "dict"),
    ("sweep-scalar", dict(sweep={"restitution": 0.5}), "sweep['restitution']", "list"),
    ("sweep-empty", dict(sweep={"restitution": []}), "sweep['restitution']", "1 to"),
    ("sweep-and-param", dict(params={"restitution": 0.5}, sweep={"restitution": [0.2]}),
     "sweep", "not also given in params"),
    ("sweep-same-variant", dict(sweep={"restitution": [0.5, "0.5"]}), "--sweep/--set",
     "distinct variants"),
    ("unknown-case", dict(cases="elastic_impac"), "case", "did you mean 'elastic_impact'"),
    ("case-not-a-name", dict(cases=[1]), "cases", "a name or a list of names"),
    ("unknown-engine", dict(engines="lamps"), "--engine", "did you mean 'lammps'"),
    ("jobs-zero", dict(jobs=0), "--jobs", "integer >= 1"),
    ("timeout-negative", dict(timeout_s=-1.0), "--timeout", "positive"),
    ("params-without-case", dict(cases=None, params={"restitution": 0.5}), "--set/--sweep",
     "CASE"),
    ("unknown-suite", dict(cases=None, suite="nope"), "--suite", "default"),
    ("dt-above-critical", dict(params={"dt_fraction": 2.0}), "dt_fraction", "force_dt"),
]


@pytest.mark.parametrize("kwargs,field,words", [(k, f, w) for _, k, f, w in BAD],
                         ids=[i for i, *_ in BAD])
def test_bad_input_raises_input_error_naming_the_field_and_writes_nothing(
        kwargs, field, words, tmp_path, monkeypatch):
    monkeypatch.delenv("WORKBENCH_CONFIG", raising=False)
    monkeypatch.chdir(tmp_path)
    call = {"cases": CASE, "engines": ENGINE, **kwargs}
    with pytest.raises(InputError) as err:
        workbench.run(out=tmp_path / "out", **call)
    assert err.value.field == field, str(err.value)
    assert words in str(err.value)
    assert list(tmp_path.iterdir()) == [], "bad input must write nothing"


def test_load_of_a_folder_without_a_summary_is_input_error(tmp_path):
    with pytest.raises(InputError) as err:
        workbench.load(tmp_path)
    assert err.value.field == "DIR"


def test_write_report_writes_the_files_asked_for(results, tmp_path):
    path = results.write_report()
    assert path == results.out / "report.html"
    for name in ("report.html", "report.md", "summary.json", "junit.xml"):
        assert (results.out / name).stat().st_size > 0
    assert json.loads((results.out / "summary.json").read_text()) == results.summary

    elsewhere = tmp_path / "elsewhere"
    path = results.write_report(formats=("md", "json"), out=elsewhere)
    assert path == elsewhere / "report.md"
    assert sorted(p.name for p in elsewhere.iterdir()) == ["report.md", "summary.json"]
    assert CASE in path.read_text()
    # the copy's runs point at the run directories, which stay in the results folder
    copied = json.loads((elsewhere / "summary.json").read_text())
    for run in copied["runs"]:
        assert Path(run["run_dir"]).is_absolute() and Path(run["run_dir"]).is_dir()
        assert Path(run["run_dir"]).parent == (results.out / "runs").resolve()

    with pytest.raises(InputError) as err:
        results.write_report(formats="pdf")
    assert err.value.field == "formats" and "html, md, json, junit" in str(err.value)


def test_the_overview_names_the_folder_the_status_and_the_counts(results):
    text = repr(results)
    assert str(results.out) in text and f"exit status {results.exit_status}" in text
    n_pass = int((results.checks["verdict"] == "pass").sum())
    assert "2 runs (ok 2)" in text and f"pass {n_pass}" in text
    page = results._repr_html_()
    assert "<table" in page and CASE in page and f"{n_pass} pass" in page


def test_import_workbench_loads_neither_the_api_nor_pandas():
    """The command line imports workbench for every command: the API comes on first use."""
    code = ("import sys, workbench; assert 'workbench.api' not in sys.modules; "
            "assert 'pandas' not in sys.modules; workbench.run; "
            "assert 'workbench.api' in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)
