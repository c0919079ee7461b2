"""Engine aliases in the configuration (issue 13, item 5): ``[engines.NAME] adapter = "..."``
runs a built-in adapter under its own name with its own launch settings, so two builds of one
engine run side by side in one suite, one report and ``workbench compare``."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from workbench.bench import pinned, select_engines
from workbench.cases import get_case
from workbench.engines import ENGINE_NAMES, all_engines, check_engine_name, get_engine
from workbench.errors import ConfigError, InputError
from workbench.planning import mpi_capable
from workbench.profile import load_config

LIGGGHTS = shutil.which("liggghts")
NAMED = "(the alias name)"  # how an error about the name itself names its key


def write_config(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "aliases.toml"
    path.write_text(text)
    return path


def own_alias_config(tmp_path: Path, threads: int = 2) -> Path:
    return write_config(tmp_path, f'[engines.own-b]\nadapter = "own"\nthreads = {threads}\n')


def run_pair(cli, tmp_path: Path, config: Path, engines: tuple[str, str]) -> dict:
    """``workbench run elastic_impact`` on both engines into tmp_path/out; the summary."""
    args = [a for e in engines for a in ("--engine", e)]
    proc = cli("--config", str(config), "run", "elastic_impact", *args, "--out", "out",
               cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return json.loads((tmp_path / "out" / "summary.json").read_text())


def cross_rows(summary: dict, engine: str, reference: str) -> list[dict]:
    return [c for c in summary["checks"] if c["engine"] == engine
            and c["reference_kind"] == f"engine:{reference}"]


def assert_same_build(summary: dict, a: str, b: str) -> None:
    """Both runs ok under their own names, and every cross-engine row between them passes
    with no difference at all (one build, one scenario: the same numbers)."""
    runs = {r["engine"]: r for r in summary["runs"]}
    assert set(runs) == {a, b}
    assert all(r["status"] == "ok" for r in runs.values())
    assert runs[a]["run_dir"] != runs[b]["run_dir"]
    assert runs[a]["observables"] == runs[b]["observables"]
    for x, y in ((a, b), (b, a)):
        rows = cross_rows(summary, x, y)
        assert rows, f"no cross-engine rows of {x} against {y}"
        assert {c["verdict"] for c in rows} == {"pass"}
        assert {c["rel_error"] for c in rows if c["rel_error"] is not None} == {0.0}


# --- the configuration and the registry (pure) ---------------------------------------------
def test_an_alias_is_its_adapter_under_its_own_name_after_the_built_in_engines(tmp_path):
    config = load_config(write_config(
        tmp_path, '[engines.liggghts-dev]\nadapter = "liggghts"\nexecutable = "/opt/x/lmp"\n'
        'threads = 3\n[engines.own_b]\nadapter = "own"\n'), known_engines=ENGINE_NAMES)
    engines = all_engines(config)
    assert [e.name for e in engines] == [*ENGINE_NAMES, "liggghts-dev", "own_b"]
    dev = get_engine("liggghts-dev", config)
    builtin = get_engine("liggghts", config)
    assert type(dev) is type(builtin) and dev.adapter == builtin.adapter == "liggghts"
    assert dev.name == "liggghts-dev" and builtin.name == "liggghts"
    assert dev.executable() == "/opt/x/lmp" and dev.profile.threads == 3
    assert builtin.profile.threads == 1  # the alias's settings are its own
    assert mpi_capable(dev) == mpi_capable(builtin) is True
    assert check_engine_name("own_b", config) == "own_b"


def test_an_alias_of_another_configuration_is_an_unknown_engine_listing_the_known_names(
        tmp_path):
    config = load_config(own_alias_config(tmp_path), known_engines=ENGINE_NAMES)
    with pytest.raises(InputError) as err:
        check_engine_name("own-c", config)
    assert "own-b" in str(err.value) and "did you mean" in str(err.value)
    with pytest.raises(InputError):
        check_engine_name("own-b", load_config(write_config(tmp_path, ""),
                                               known_engines=ENGINE_NAMES))


@pytest.mark.parametrize("table, field, value", [
    ('[engines.x-y]\nadapter = "ligghts"\n', "[engines.x-y] adapter", "'ligghts'"),
    ('[engines.x-y]\nadapter = 3\n', "[engines.x-y] adapter", "3"),
    ('[engines.liggghts]\nadapter = "lammps"\n', "[engines.liggghts] adapter", "'lammps'"),
    ('[engines."two words"]\nadapter = "own"\n', f"[engines.two words] {NAMED}",
     "'two words'"),
    ('[engines."-x"]\nadapter = "own"\n', f"[engines.-x] {NAMED}", "'-x'"),
    ('[engines.YADE]\nadapter = "yade"\n', f"[engines.YADE] {NAMED}", "'YADE'"),
    ('[engines.own-b]\nadapter = "own"\nexe = "/x"\n', "[engines.own-b] key", "'exe'"),
])
def test_a_bad_alias_is_a_config_error_naming_the_file_the_key_and_the_allowed_values(
        tmp_path, table, field, value):
    path = write_config(tmp_path, table)
    with pytest.raises(ConfigError) as err:
        load_config(path, known_engines=ENGINE_NAMES)
    msg = str(err.value)
    assert msg.startswith(f"{path}: {field}: got {value}"), msg
    assert "allowed:" in msg


def test_a_built_in_engine_may_name_itself_as_its_adapter(tmp_path):
    config = load_config(write_config(tmp_path, '[engines.yade]\nadapter = "yade"\n'
                                      'threads = 2\n'), known_engines=ENGINE_NAMES)
    assert config.aliases == ()
    assert [e.name for e in all_engines(config)] == list(ENGINE_NAMES)
    assert get_engine("yade", config).profile.threads == 2


def test_an_own_alias_runs_owns_tangential_rule_and_emulates_others_like_own(tmp_path):
    """What depends on the kind of engine reads the adapter: own-b's native rule is own's, and
    tangential_rule=ENGINE means the same on a LIGGGHTS alias as on LIGGGHTS."""
    config = load_config(write_config(
        tmp_path, f'[engines.own-b]\nadapter = "own"\n[engines.liggghts-dev]\n'
        f'adapter = "liggghts"\nexecutable = {json.dumps(LIGGGHTS or "/x")}\n'),
        known_engines=ENGINE_NAMES)
    case = get_case("oblique_impact")
    for rule in ("native", *ENGINE_NAMES):
        scenario = case.build(case.resolve({"tangential_rule": rule}))
        own, own_b = get_engine("own", config), get_engine("own-b", config)
        assert own_b.native_parameters(scenario) == own.native_parameters(scenario)
        lig, dev = get_engine("liggghts", config), get_engine("liggghts-dev", config)
        assert dev.supports(scenario).ok == lig.supports(scenario).ok
        assert dev.supports(scenario).reason == lig.supports(scenario).reason


def test_bench_takes_an_alias_and_keeps_its_name_on_one_core(tmp_path):
    config = load_config(own_alias_config(tmp_path, threads=4), known_engines=ENGINE_NAMES)
    (engine,) = select_engines(["own-b"], config)
    one_core = pinned(engine)
    assert (one_core.name, one_core.adapter, one_core.profile.threads) == ("own-b", "own", 1)
    assert "own-b" in [e.name for e in select_engines(None, config)]


# --- the command line --------------------------------------------------------------------
def test_doctor_lists_an_alias_with_its_adapter(cli, tmp_path):
    config = own_alias_config(tmp_path)
    proc = cli("--config", str(config), "doctor", "--json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    rows = {r["name"]: r for r in json.loads(proc.stdout)}
    assert list(rows) == [*ENGINE_NAMES, "own-b"]
    assert {name: r["adapter"] for name, r in rows.items()} == {
        **{n: n for n in ENGINE_NAMES}, "own-b": "own"}
    assert rows["own-b"]["available"] is True
    assert rows["own-b"]["capabilities"] == rows["own"]["capabilities"]


@pytest.mark.parametrize("table, needle", [
    ('[engines.own-b]\nadapter = "owm"\n', "[engines.own-b] adapter: got 'owm'"),
    ('[engines."own b"]\nadapter = "own"\n', "[engines.own b] (the alias name): got 'own b'"),
])
def test_a_bad_alias_config_exits_2_naming_the_key_and_writes_nothing(cli, tmp_path, table,
                                                                      needle):
    config = write_config(tmp_path, table)
    proc = cli("--config", str(config), "run", "elastic_impact", "--engine", "own", "--out",
               "out", cwd=tmp_path)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert needle in proc.stderr and "allowed:" in proc.stderr
    assert not (tmp_path / "out").exists()


def test_an_alias_that_cannot_run_here_is_bad_input_not_left_out(cli, tmp_path):
    """The user wrote the alias down: a suite without it would be a silent surprise."""
    empty = tmp_path / "bin"
    empty.mkdir()
    config = write_config(tmp_path, '[engines.lig2]\nadapter = "liggghts"\n')
    proc = cli("--config", str(config), "run", "elastic_impact", "--out", "out",
               cwd=tmp_path, env={"PATH": str(empty)})
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "[engines.lig2] adapter: got 'liggghts'" in proc.stderr
    assert "not found on PATH" in proc.stderr
    assert not (tmp_path / "out").exists()


def test_own_and_its_alias_run_side_by_side_and_agree_exactly(cli, tmp_path):
    summary = run_pair(cli, tmp_path, own_alias_config(tmp_path, threads=2), ("own", "own-b"))
    assert_same_build(summary, "own", "own-b")
    runs = {r["engine"]: r for r in summary["runs"]}
    assert {r["engine_adapter"] for r in runs.values()} == {"own"}
    assert (runs["own"]["threads"], runs["own-b"]["threads"]) == (1, 2)
    assert runs["own-b"]["native_parameters"] == runs["own"]["native_parameters"]
    declared = {e["name"]: e for e in summary["engines"]}
    assert declared["own-b"]["adapter"] == "own"
    assert declared["own-b"]["style"]["color"] == declared["own"]["style"]["color"]
    assert declared["own-b"]["style"]["linestyle"] != declared["own"]["style"]["linestyle"]
    report = (tmp_path / "out" / "report.md").read_text()
    assert "| case | own | own-b |" in report


@pytest.mark.engine
def test_two_liggghts_builds_run_in_one_suite_one_report_and_compare(cli, tmp_path):
    assert LIGGGHTS, "liggghts is installed by the set-up"
    config = write_config(tmp_path, '[engines.liggghts-dev]\nadapter = "liggghts"\n'
                          f'executable = {json.dumps(LIGGGHTS)}\n')
    summary = run_pair(cli, tmp_path, config, ("liggghts", "liggghts-dev"))
    assert_same_build(summary, "liggghts", "liggghts-dev")
    runs = {r["engine"]: r for r in summary["runs"]}
    assert {r["engine_adapter"] for r in runs.values()} == {"liggghts"}
    assert "-liggghts-dev-" in Path(runs["liggghts-dev"]["run_dir"]).name
    stored = json.loads((Path(runs["liggghts-dev"]["run_dir"]) / "run.json").read_text())
    assert stored["record"]["engine"] == "liggghts-dev"
    assert stored["record"]["engine_adapter"] == "liggghts"
    proc = cli("--config", str(config), "compare", "out", "out", "--format", "json",
               cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rows = json.loads(proc.stdout)
    assert {r["engine"] for r in rows} == {"liggghts", "liggghts-dev"}
    assert {r["verdict"] for r in rows} == {"pass"}
