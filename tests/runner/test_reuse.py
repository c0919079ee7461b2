"""Reuse can never hand back a stale verdict: only the engine run is cached (its observables
and checks are recomputed from the stored tables every time), and the run key covers the
engine build (executable path and content, its main library, own_solver's source) and every
configuration entry that changes a run."""

from __future__ import annotations

import json
import sys

from comparisons.checks import Tolerance
from workbench import cli
from workbench.cases import get_case
from workbench.engines import get_engine
from workbench.profile import load_config

CASE = "elastic_impact"


def _run(argv, capsys):
    rc = cli.main(argv)
    return rc, capsys.readouterr().out


def test_a_tightened_tolerance_changes_the_verdict_of_a_reused_run(tmp_path, capsys,
                                                                   monkeypatch):
    out = str(tmp_path / "out")
    rc, text = _run(["run", CASE, "--engine", "own", "--out", out], capsys)
    assert rc == 0
    before = json.loads((tmp_path / "out" / "summary.json").read_text())
    run_json = next((tmp_path / "out" / "runs").glob("*/run.json")).read_text()
    case = get_case(CASE)
    tight = dict(case.tolerances, max_normal_force_N=Tolerance(1e-12))
    monkeypatch.setattr(type(case), "tolerances", tight)
    rc, text = _run(["run", CASE, "--engine", "own", "--out", out], capsys)
    assert "(reused)" in text and rc == 1  # the engine run reused, the check redone
    after = json.loads((tmp_path / "out" / "summary.json").read_text())

    def verdict(summary):
        return next(c["verdict"] for c in summary["checks"] if c["observable"]
                    == "max_normal_force_N" and c["reference_kind"] == "theory")

    assert verdict(before) == "pass" and verdict(after) == "fail"
    assert next((tmp_path / "out" / "runs").glob("*/run.json")).read_text() == run_json


def test_another_executable_or_environment_makes_a_new_run_and_the_same_one_reuses(
        tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("WORKBENCH_CONFIG", raising=False)
    wrapper = tmp_path / "python-wrapper"
    wrapper.write_text(f'#!/bin/sh\nexec "{sys.executable}" "$@"\n')
    wrapper.chmod(0o755)
    configs = {
        "plain": "",
        "wrapper": f'[engines.own]\nexecutable = "{wrapper}"\n',
        "env": '[engines.own]\nenv = { WORKBENCH_TEST_MARK = "1" }\n',
    }
    out = str(tmp_path / "out")
    notes = {}
    for name, text in [*configs.items(), ("wrapper", configs["wrapper"])]:
        cfg = tmp_path / f"{name}.toml"
        cfg.write_text(text)
        rc, notes[name] = _run(["--config", str(cfg), "run", CASE, "--engine", "own",
                                "--out", out], capsys)
        assert rc == 0
    runs = sorted(p.name for p in (tmp_path / "out" / "runs").iterdir())
    assert len(runs) == 3  # plain, wrapper, env: each its own run
    assert "(reused)" in notes["wrapper"]  # the second wrapper run reused the first


def test_the_run_key_names_the_build_of_every_engine():
    for name in ("own", "liggghts", "yade", "lammps"):
        engine = get_engine(name, load_config(None))
        identity = engine.identity()
        assert identity and all(len(d) == 64 for d in identity.values()), (name, identity)
    assert "own_solver sources" in get_engine("own").identity()
    assert any("liblammps" in p for p in get_engine("lammps").identity())
    assert any("libliggghts" in p for p in get_engine("liggghts").identity())
    assert any("libpkg_dem" in p for p in get_engine("yade").identity())
