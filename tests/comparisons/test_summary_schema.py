"""summary.json against its JSON Schema (comparisons/schema/summary.schema.json).

Validated: the synthetic results of :mod:`synthetic_results` (as built and as completed by
``write_reports``), and a real summary written by ``workbench run`` on the own engine
(elastic_impact default, plus its teaching variant above dt_crit, which adds the stability row
and ``status_expected``), then rewritten by ``workbench report DIR --format json``. Negative
tests show the schema refuses what the contract forbids, each error naming its JSON path.
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("jsonschema", reason="jsonschema is a test dependency "
                    "(pip install jsonschema)")

from synthetic_results import build_results  # noqa: E402  (tests/comparisons on sys.path)

from comparisons.checks import VERDICTS  # noqa: E402
from comparisons.report import write_reports  # noqa: E402
from comparisons.schema import (  # noqa: E402
    SCHEMA_PATH,
    SummarySchemaError,
    load_schema,
    validate_summary,
)

CASE = "elastic_impact"
UNSTABLE = ["--set", "dt_fraction=1.5", "--set", "force_dt=true"]


def _main(argv: list[str]) -> int:
    from workbench import cli

    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        return cli.main(argv)


@pytest.fixture(scope="module")
def real(tmp_path_factory):
    """A results folder written by the workbench: two own runs of elastic_impact (the default,
    then — a second command into the same folder, which keeps and re-checks the first — the
    teaching variant above dt_crit), then ``workbench report OUT --format json``.
    Returns (out, summary as ``run`` wrote it, summary as ``report`` rewrote it)."""
    out = tmp_path_factory.mktemp("schema") / "out"
    with pytest.MonkeyPatch.context() as mp:
        mp.delenv("WORKBENCH_CONFIG", raising=False)
        rc = _main(["run", CASE, "--engine", "own", "--out", str(out)])
        assert rc != 2, "bad input: nothing was run"
        rc = _main(["run", CASE, "--engine", "own", *UNSTABLE, "--out", str(out)])
        assert rc != 2, "bad input: nothing was run"
        from_run = (out / "summary.json").read_text()
        assert _main(["report", str(out), "--format", "json"]) == 0
        from_report = (out / "summary.json").read_text()
    return out, from_run, from_report


def _fresh(real) -> dict:
    return json.loads(real[2])


def _ok_run(summary: dict) -> int:
    """The index of the default variant's run (status ok, no status_expected)."""
    return next(k for k, r in enumerate(summary["runs"]) if r["variant"] == "default")


def _refused(summary, path: str, *words: str) -> SummarySchemaError:
    with pytest.raises(SummarySchemaError) as info:
        validate_summary(summary)
    err = info.value
    assert err.path == path, str(err)
    assert path in str(err)
    for w in words:
        assert w in str(err), (w, str(err))
    return err


# --- the schema itself ------------------------------------------------------------------------
def test_the_schema_is_valid_draft_2020_12_and_loads_through_importlib_resources():
    from jsonschema import Draft202012Validator

    schema = load_schema()
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    Draft202012Validator.check_schema(schema)
    assert schema == json.loads(Path(SCHEMA_PATH).read_text(encoding="utf-8"))
    schema["title"] = "changed"
    assert load_schema()["title"] != "changed"  # a fresh copy each call


def test_the_schema_enums_are_the_codes_own():
    from workbench.engines import ENGINE_NAMES

    defs = load_schema()["$defs"]
    assert defs["verdict"]["enum"] == list(VERDICTS)
    assert all(re.fullmatch(defs["engine"]["pattern"], name) for name in ENGINE_NAMES)
    assert set(defs["status"]["enum"]) == {"ok", "unsupported", "error", "timeout",
                                           "interrupted", "unstable"}
    assert defs["tolerance_kind"]["enum"] == ["rel", "abs"]
    kinds = ["theory", "theory:none", "theory:rule", "theory:euler-bernoulli",
             *(f"engine:{name}" for name in ENGINE_NAMES)]
    assert all(re.fullmatch(defs["reference_kind"]["pattern"], k) for k in kinds)
    for bad in ("engine:", "theory:", "Theory", "engine:Own"):
        assert not re.fullmatch(defs["reference_kind"]["pattern"], bad)


def test_importing_the_loader_does_not_import_jsonschema():
    code = ("import sys, comparisons.schema as s; s.load_schema(); "
            "sys.exit('jsonschema' in sys.modules)")
    proc = subprocess.run([sys.executable, "-c", code], cwd=Path(__file__).resolve().parents[2],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr


# --- real and synthetic summaries ---------------------------------------------------------
def test_a_real_run_summary_and_its_report_rewrite_validate(real):
    out, from_run, from_report = real
    for text in (from_run, from_report):
        validate_summary(text)
        summary = json.loads(text)
        validate_summary(summary)
        variants = {(r["case"], r["variant"], r["engine"]) for r in summary["runs"]}
        assert variants == {(CASE, "default", "own"),
                            (CASE, "dt_fraction=1.5,force_dt=true", "own")}
        assert any(c["observable"] == "stability" for c in summary["checks"])
        run = next(r for r in summary["runs"] if r["variant"] == "default")
        assert {"key", "mpi_ranks", "threads", "timeout_s", "argv", "exit_code"} <= set(run)
        assert run["params"]["wall_youngs_modulus_Pa"] == "inf"
    validate_summary(out / "summary.json")  # a path works too


@pytest.mark.parametrize("options", [{}, {"disagree": True}, {"with_yade": False}],
                         ids=["agree", "disagree", "no-yade"])
def test_the_synthetic_summaries_validate_as_built_and_as_reported(tmp_path, options):
    out = tmp_path / "results"
    summary = build_results(out, **options)
    validate_summary(summary)
    write_reports(out, summary, ["json"])  # adds the cross-engine and curve checks
    completed = json.loads((out / "summary.json").read_text())
    assert any(c["reference_kind"].startswith("engine:") for c in completed["checks"])
    validate_summary(completed)


def test_the_case_and_engine_declarations_are_checked_too(real):
    summary = _fresh(real)
    assert summary["cases"][0]["name"] == CASE and summary["engines"][0]["name"] == "own"
    validate_summary(summary)
    declared = summary["cases"][0]["variants"][0]
    declared["curves"].append(dict(declared["curves"][0], figure="pie-chart"))
    _refused(summary, f"$.cases[0].variants[0].curves[{len(declared['curves']) - 1}].figure",
             "pie-chart")
    summary = _fresh(real)
    summary["cases"][0]["notes"]["physics"] = ""
    _refused(summary, "$.cases[0].notes.physics", "non-empty")
    summary = _fresh(real)
    summary["cases"] = [CASE]
    _refused(summary, "$.cases[0]", "object")
    summary = _fresh(real)
    summary["engines"][0]["style"] = "black"
    _refused(summary, "$.engines[0].style", "object")


# --- what the schema refuses ----------------------------------------------------------------
def test_a_nan_token_in_the_json_text_is_refused_at_its_path(real):
    text = real[2]
    summary = json.loads(text)
    i = next(k for k, c in enumerate(summary["checks"]) if isinstance(c["value"], float))
    summary["checks"][i]["value"] = "__NAN__"
    bad = json.dumps(summary).replace('"__NAN__"', "NaN")
    _refused(bad, f"$.checks[{i}].value", "NaN token")
    inf = json.dumps(summary).replace('"__NAN__"', "-Infinity")
    _refused(inf, f"$.checks[{i}].value", "-Infinity token")


@pytest.mark.parametrize("value", [float("nan"), float("inf")], ids=["nan", "inf"])
def test_a_non_finite_number_where_a_number_is_required_is_refused(real, value):
    summary = _fresh(real)
    summary["runs"][0]["wall_s"] = value
    _refused(summary, "$.runs[0].wall_s", "non-finite")
    summary = _fresh(real)
    name = next(iter(summary["runs"][0]["params"]))
    summary["runs"][0]["params"][name] = value  # an infinite parameter is the string "inf"
    _refused(summary, f"$.runs[0].params.{name}", "non-finite")


def test_an_infinite_observable_written_as_a_string_is_refused(real):
    summary = _fresh(real)
    run = next(r for r in summary["runs"] if r["observables"])
    i = summary["runs"].index(run)
    name = next(iter(run["observables"]))
    run["observables"][name] = "inf"  # a non-finite observable is null, not "inf"
    _refused(summary, f"$.runs[{i}].observables.{name}", "'inf' is not of type")


def test_an_unknown_verdict_is_refused(real):
    summary = _fresh(real)
    summary["checks"][1]["verdict"] = "maybe"
    _refused(summary, "$.checks[1].verdict", "'maybe' is not one of")


@pytest.mark.parametrize("verdict", ["fail", "not-comparable", "unsupported", "error"])
def test_a_verdict_other_than_pass_without_a_reason_is_refused(real, verdict):
    summary = _fresh(real)
    summary["checks"][0].update(verdict=verdict, reason="")
    _refused(summary, "$.checks[0].reason", "a reason for every verdict other than pass")


def test_a_pass_needs_no_reason_but_a_value_and_a_reference(real):
    summary = _fresh(real)
    i = next(k for k, c in enumerate(summary["checks"]) if c["observable"] != "stability")
    summary["checks"][i].update(verdict="pass", reason="")
    validate_summary(summary)
    summary["checks"][i]["value"] = None
    _refused(summary, f"$.checks[{i}].value", "neither is missing")


@pytest.mark.parametrize("field", ["case", "variant", "params", "engine", "engine_version",
                                   "status", "reason", "wall_s", "run_dir",
                                   "native_parameters", "observables"])
def test_a_missing_required_run_field_is_refused(real, field):
    summary = _fresh(real)
    del summary["runs"][0][field]
    _refused(summary, "$.runs[0]", f"'{field}' is a required property")


def test_a_missing_required_check_field_is_refused(real):
    summary = _fresh(real)
    del summary["checks"][0]["tolerance_kind"]
    _refused(summary, "$.checks[0]", "'tolerance_kind' is a required property")


def test_an_unknown_top_level_key_is_refused(real):
    summary = _fresh(real)
    summary["extra"] = {}
    _refused(summary, "$", "'extra' was unexpected")
    summary = _fresh(real)
    del summary["schema_version"]
    _refused(summary, "$", "'schema_version' is a required property")
    summary = _fresh(real)
    summary["schema_version"] = 2
    _refused(summary, "$.schema_version")


@pytest.mark.parametrize(("where", "change", "field", "words"), [
    ("runs", {"status": "done", "reason": "why"}, "status", "is not one of"),
    ("runs", {"status": "error", "reason": ""}, "reason", "every run that is not ok says why"),
    ("runs", {"engine": "PFC 3D"}, "engine", "does not match"),
    ("runs", {"variant": "default,"}, "variant", "does not match"),
    ("runs", {"mpi_ranks": 0}, "mpi_ranks", "less than the minimum"),
    ("runs", {"exit_code": "0"}, "exit_code", "is not of type"),
    ("runs", {"engine_version": None}, "status", "an unknown engine version only"),
    ("runs", {"status_expected": True}, "status", "status_expected marks an expected blow-up"),
    ("runs", {"run_dir": None}, "run_dir", "is not of type"),  # it has a key: it ran somewhere
    ("checks", {"tolerance_kind": "pct"}, "tolerance_kind", "is not one of"),
    ("checks", {"tolerance_kind": None}, "tolerance_kind", "is not one of"),
    ("checks", {"reference_kind": "engine:PFC"}, "reference_kind", "does not match"),
    ("checks", {"reference_kind": "analytic"}, "reference_kind", "does not match"),
    ("checks", {"rel_error": -0.5}, "rel_error", "less than the minimum"),
    ("checks", {"value": "1.0"}, "value", "is not of type"),
], ids=lambda x: ",".join(f"{k}={v!r}" for k, v in x.items()) if isinstance(x, dict) else None)
def test_a_wrong_value_is_refused_at_its_field(real, where, change, field, words):
    summary = _fresh(real)
    i = _ok_run(summary) if where == "runs" else next(
        k for k, c in enumerate(summary["checks"]) if c["observable"] != "stability")
    summary[where][i].update(change)
    _refused(summary, f"$.{where}[{i}].{field}", words)


def test_the_stability_row_compares_a_status_with_unstable(real):
    summary = _fresh(real)
    i = next(k for k, c in enumerate(summary["checks"]) if c["observable"] == "stability")
    bad = copy.deepcopy(summary)
    bad["checks"][i]["reference"] = "stable"
    _refused(bad, f"$.checks[{i}].reference", "'unstable' was expected")
    bad = copy.deepcopy(summary)
    bad["checks"][i]["value"] = "exploded"
    _refused(bad, f"$.checks[{i}].value", "is not one of")
