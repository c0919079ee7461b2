"""Engine detection, version parsing and the configuration override (issue: foundation)."""

from __future__ import annotations

import json
import re
import shutil
import stat

import pytest

from workbench.engines import ENGINE_NAMES, get_engine
from workbench.errors import ConfigError, InputError
from workbench.profile import load_config


def doctor(cli, tmp_path, *extra, env=None):
    proc = cli("doctor", "--json", *extra, cwd=tmp_path, env=env)
    assert proc.returncode == 0, proc.stderr
    return {row["name"]: row for row in json.loads(proc.stdout)}


@pytest.mark.engine
def test_doctor_lists_all_four_engines_available_with_versions_parsed_from_the_engines(
        cli, tmp_path):
    rows = doctor(cli, tmp_path)
    assert list(rows) == list(ENGINE_NAMES)
    for name, row in rows.items():
        assert row["available"] is True, (name, row["reason"])
        assert set(row) >= {"name", "available", "version", "reason", "capabilities"}
        assert isinstance(row["capabilities"], list) and row["capabilities"]
    assert rows["liggghts"]["version"] == "LIGGGHTS-PUBLIC 3.8.0"
    assert rows["yade"]["version"] == "2023.02a"
    assert re.fullmatch(r"22 Jul 2025.*Update 4", rows["lammps"]["version"])
    assert re.fullmatch(r"\d+\.\d+\.\d+", rows["own"]["version"])


@pytest.mark.engine
def test_lammps_capabilities_report_granular_and_bpm(cli, tmp_path):
    caps = doctor(cli, tmp_path)["lammps"]["capabilities"]
    assert "GRANULAR" in caps and "BPM" in caps


@pytest.mark.engine
def test_liggghts_capabilities_say_it_has_no_breakable_bonds(cli, tmp_path):
    caps = doctor(cli, tmp_path)["liggghts"]["capabilities"]
    assert "no-bonds" in caps


def test_an_engine_missing_from_path_is_unavailable_with_a_reason_and_no_crash(cli, tmp_path):
    empty = tmp_path / "bin"
    empty.mkdir()
    rows = doctor(cli, tmp_path, env={"PATH": str(empty)})
    for name in ("liggghts", "yade"):
        assert rows[name]["available"] is False
        assert "not found on PATH" in rows[name]["reason"]
        assert "apt-get install" in rows[name]["reason"]
    assert rows["own"]["available"] is True


def test_a_configured_path_that_does_not_exist_is_unavailable_with_the_path_in_the_reason(
        cli, tmp_path):
    cfg = tmp_path / "workbench.toml"
    cfg.write_text('[engines.liggghts]\nexecutable = "/nonexistent/liggghts"\n'
                   '[engines.lammps]\nexecutable = "/nonexistent/lmp"\n')
    rows = doctor(cli, tmp_path, env={"WORKBENCH_CONFIG": str(cfg)})
    for name, path in (("liggghts", "/nonexistent/liggghts"), ("lammps", "/nonexistent/lmp")):
        assert rows[name]["available"] is False
        assert path in rows[name]["reason"] and str(cfg) in rows[name]["reason"]


@pytest.mark.engine
def test_the_configuration_override_is_the_executable_that_is_probed(cli, tmp_path):
    real = shutil.which("liggghts")
    assert real, "liggghts is installed by the set-up"
    marker = tmp_path / "probed"
    wrapper = tmp_path / "my-liggghts"
    wrapper.write_text(f"#!/bin/sh\ntouch {marker}\nexec {real} \"$@\"\n")
    wrapper.chmod(wrapper.stat().st_mode | stat.S_IEXEC)
    cfg = tmp_path / "cfg.toml"
    cfg.write_text(f'[engines.liggghts]\nexecutable = "{wrapper}"\n')
    proc = cli("--config", str(cfg), "doctor", "--json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    rows = {r["name"]: r for r in json.loads(proc.stdout)}
    assert rows["liggghts"]["available"] is True
    assert rows["liggghts"]["executable"] == str(wrapper)
    assert rows["liggghts"]["version"] == "LIGGGHTS-PUBLIC 3.8.0"
    assert marker.exists()


def test_a_config_file_in_the_working_directory_is_found(tmp_path, monkeypatch):
    monkeypatch.delenv("WORKBENCH_CONFIG", raising=False)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "workbench.toml").write_text(
        '[engines.yade]\nexecutable = "/opt/yade/bin/yade"\nlauncher = ["nice", "-n", "5"]\n'
        'threads = 2\n')
    config = load_config(known_engines=ENGINE_NAMES)
    profile = config.profile("yade")
    assert profile.executable == "/opt/yade/bin/yade"
    assert profile.launcher == ("nice", "-n", "5")
    assert profile.environment({})["OMP_NUM_THREADS"] == "2"
    assert get_engine("yade", config).executable() == "/opt/yade/bin/yade"


@pytest.mark.parametrize("text, field", [
    ('[engines.lammpz]\nexecutable = "/x"\n', "lammpz"),
    ('[engines.yade]\nexecutabel = "/x"\n', "executabel"),
    ('[engines.yade]\nlauncher = "mpirun -np 2"\n', "launcher"),
    ('[engines.yade]\nthreads = 0\n', "threads"),
    ('[engines.yade\n', "valid TOML"),
])
def test_a_bad_configuration_entry_is_refused_naming_the_entry(tmp_path, text, field):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    with pytest.raises(ConfigError) as err:
        load_config(cfg, known_engines=ENGINE_NAMES)
    assert field in str(err.value)


def test_a_bad_configuration_file_exits_2_from_the_command_line(cli, tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text('[engines.liggghts]\nexecutable = 3\n')
    proc = cli("--config", str(cfg), "doctor", cwd=tmp_path)
    assert proc.returncode == 2
    assert "executable" in proc.stderr and "path string" in proc.stderr


def test_an_unknown_engine_name_lists_the_known_ones_with_a_did_you_mean():
    with pytest.raises(InputError) as err:
        get_engine("ligghts")
    msg = str(err.value)
    assert "liggghts" in msg and "did you mean" in msg
    for name in ENGINE_NAMES:
        assert name in msg
