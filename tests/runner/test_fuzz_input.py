"""Property-based fuzzing of the input paths (hypothesis): whatever the text of a --set value or
the typed value of a case parameter, the workbench either refuses it with an InputError (exit
2) or builds a valid scenario that renders into engine input; never a traceback. A value that
is not a number or an enumerated word never reaches an engine input file verbatim, so no input
can inject engine commands."""

from __future__ import annotations

import contextlib
import io
import math
import re

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from workbench import cli
from workbench.cases import all_cases, get_case
from workbench.engines.lammps import LammpsEngine
from workbench.engines.liggghts import LiggghtsEngine
from workbench.errors import InputError
from workbench.planning import plan

CASES = [c.name for c in all_cases()]
PARAMS = sorted({(c.name, p.name) for c in all_cases() for p in c.parameters})
WORDS = sorted({w for c in all_cases() for p in c.parameters for w in p.choices}
               | {"true", "false", "auto", "inf", "-inf", "nan"})
INJECTIONS = ["0.01\nshell rm -rf /", "1; run 100", "sphere_wall\nrun 0", "${x}", "$(id)",
              "{{ 7*7 }}", "0.5 # comment", "1e-3\x00", "hertz\r\nclear", "'; import os"]
NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")
FUZZ = settings(max_examples=120, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

values = st.one_of(
    st.text(max_size=20),
    st.sampled_from(WORDS + INJECTIONS),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-10**6, max_value=10**6).map(str),
    st.floats(min_value=1e-9, max_value=1e12).map(lambda x: f"{x:.3g}"),
)


def _main(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = cli.main(argv)
    return rc, out.getvalue(), err.getvalue()


@FUZZ
@given(which=st.sampled_from(PARAMS), value=values)
def test_any_set_value_is_refused_with_exit_2_or_renders_without_raw_text(which, value):
    case, name = which
    try:  # the planning path of `workbench run`
        plan([case], [LammpsEngine()], lambda c: [{name: value.strip()}])
    except InputError:
        pass
    rc, out, err = _main(["render", case, "--engine", "lammps", "--set", f"{name}={value}"])
    assert rc in (0, 2), (rc, err)
    if rc == 2:
        assert err.startswith("workbench: bad input: ") or err.startswith("# lammps cannot")
        return
    v = value.strip()
    if not (NUMBER.match(v) or v in WORDS):
        # accepted text that is neither a plain number nor a word: it must not appear raw
        assert v not in out or len(v) <= 3, (name, value)
    for bad in ("shell", "rm -rf", "$(", "{{", "import os"):
        if bad in value:
            assert bad not in out


@FUZZ
@given(text=st.text(max_size=40))
def test_any_assignment_text_is_refused_with_exit_2_or_accepted(text):
    rc, _, err = _main(["render", "elastic_impact", "--engine", "lammps", "--set", text])
    assert rc in (0, 2), err
    if rc == 2:
        assert "allowed" in err or "cannot" in err


typed = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**9, 10**9),
                  st.booleans(), st.none(), st.sampled_from(WORDS + INJECTIONS),
                  st.text(max_size=8))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=st.sampled_from(CASES), data=st.data())
def test_any_typed_case_parameters_give_input_error_or_a_valid_renderable_scenario(case, data):
    names = [p.name for p in get_case(case).parameters]
    overrides = data.draw(st.dictionaries(st.sampled_from(names), typed, max_size=4))
    engines = [LammpsEngine(), LiggghtsEngine()]
    try:
        specs = plan([case], engines, lambda c: [overrides])
    except InputError as exc:
        assert exc.field and exc.allowed  # names the parameter and what is allowed
        return
    assert len(specs) == 2
    sc = specs[0].scenario
    assert sc.dt_s > 0 and math.isfinite(sc.dt_s) and sc.n_steps >= 1
    for engine, spec in zip(engines, specs, strict=True):
        if engine.supports(spec.scenario):
            files = engine.render(spec.scenario).files
            text = "\n".join(files.values())
            for value in overrides.values():
                if isinstance(value, str) and value not in WORDS and len(value) > 3:
                    assert value not in text


# --- paths, configuration values and sweeps (issue 10): never a traceback ---------------------
def _stub_run(monkeypatch):
    """run_all returns at once (nothing is simulated): what is fuzzed is everything before."""
    from workbench.runner import Runner

    monkeypatch.setattr(Runner, "run_all", lambda self, specs: {"schema_version": 1,
                                                                "runs": [], "checks": []})


def _no_traceback(rc, err):
    assert rc in (0, 2, 3), (rc, err)
    assert "Traceback" not in err
    if rc:
        lines = [line for line in err.splitlines() if line.startswith("workbench:")]
        assert len(lines) == 1, err


component = st.text(st.characters(blacklist_categories=("Cs",)), min_size=1, max_size=12)


@settings(max_examples=50, deadline=None, suppress_health_check=[
    HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(parts=st.lists(component, min_size=1, max_size=3),
       prefix=st.sampled_from(["tmp", "file", "proc", "devnull", "runs-file"]))
def test_any_out_path_is_refused_with_one_line_or_used(parts, prefix, tmp_path_factory,
                                                      monkeypatch):
    base = tmp_path_factory.mktemp("out")
    (base / "file").write_text("x")
    (base / "runs-file").mkdir(exist_ok=True)
    (base / "runs-file" / "runs").write_text("x")
    root = {"tmp": str(base), "file": str(base / "file"), "proc": "/proc/self",
            "devnull": "/dev/null", "runs-file": str(base / "runs-file")}[prefix]
    path = "/".join([root, *parts])
    _stub_run(monkeypatch)
    monkeypatch.chdir(base)
    rc, _, err = _main(["run", "elastic_impact", "--engine", "own", "--out", path])
    _no_traceback(rc, err)


toml_value = st.one_of(
    st.text(max_size=12).map(lambda s: '"' + s.replace("\\", "\\\\").replace('"', '\\"')
                             .replace("\n", "\\n").replace("\x00", "\\u0000")
                             .replace("\r", "\\r").replace("\t", "\\t") + '"'),
    st.integers(-10**6, 10**6).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(
        lambda x: "nan" if x != x else ("inf" if x == float("inf") else
                                        ("-inf" if x == -float("inf") else repr(x)))),
    st.booleans().map(lambda b: "true" if b else "false"),
    st.lists(st.text(max_size=5).map(lambda s: '"' + s.encode("unicode_escape").decode()
                                     .replace('"', '\\"') + '"'), max_size=3)
    .map(lambda xs: "[" + ", ".join(xs) + "]"),
    st.just('{ A = "1" }'),
)


@settings(max_examples=60, deadline=None, suppress_health_check=[
    HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(table=st.sampled_from(["engines.own", "engines.lammps", "engines.liggghts", "engine.yade",
                              "engines.lamps", "other"]),
       key=st.sampled_from(["executable", "launcher", "env", "threads", "timeout_s", "exe"]),
       value=toml_value)
def test_any_configuration_value_is_refused_with_one_line_or_used(table, key, value,
                                                                 tmp_path_factory, monkeypatch):
    base = tmp_path_factory.mktemp("cfg")
    cfg = base / "workbench.toml"
    cfg.write_text(f"[{table}]\n{key} = {value}\n")
    _stub_run(monkeypatch)
    monkeypatch.delenv("WORKBENCH_CONFIG", raising=False)
    rc, _, err = _main(["--config", str(cfg), "run", "elastic_impact", "--engine", "own",
                        "--out", str(base / "out")])
    _no_traceback(rc, err)


number = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                   st.integers(-10**9, 10**12).map(str), st.text(max_size=6))


@settings(max_examples=60, deadline=None, suppress_health_check=[
    HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(name=st.sampled_from(["restitution", "velocity_m_s", "geometry", "friction", "nope",
                             "dt_fraction"]),
       spec=st.one_of(
           st.tuples(number, number, number).map(lambda t: ":".join(t)),
           st.lists(number, min_size=1, max_size=5).map(",".join),
           st.text(max_size=20)))
def test_any_sweep_is_refused_with_one_line_or_planned(name, spec, tmp_path_factory,
                                                       monkeypatch):
    base = tmp_path_factory.mktemp("sweep")
    _stub_run(monkeypatch)
    rc, _, err = _main(["run", "elastic_impact", "--engine", "own", "--sweep", f"{name}={spec}",
                        "--out", str(base / "out")])
    _no_traceback(rc, err)
