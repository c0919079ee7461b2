"""The run store: keys cover everything that decides a result, writes are atomic, and the
results index reads every finished run into one DataFrame."""

from __future__ import annotations

import json
import math
import os

import pandas as pd
import pytest

from workbench import store
from workbench.cases import get_case
from workbench.engines.lammps import LammpsEngine

BASE = dict(scenario_json='{"dt_s":1e-06}', files={"in.lammps": "units si\nrun 10\n"},
            engine="lammps", version="22 Jul 2025", settings={"mpi_ranks": 1, "threads": 1})


def _key(**change):
    args = dict(BASE, **change)
    return store.run_key(args["scenario_json"], args["files"], args["engine"], args["version"],
                         args["settings"])


def test_the_key_is_stable_for_the_same_inputs():
    assert _key() == _key()
    assert len(_key()) == 64


@pytest.mark.parametrize("change", [
    {"scenario_json": '{"dt_s":1.0000000000000002e-06}'},          # one ulp
    {"files": {"in.lammps": "units si\nrun 10 \n"}},               # template text
    {"files": {"in.lammps": "units si\nrun 10\n", "extra": ""}},   # another input file
    {"engine": "liggghts"},
    {"version": "2 Aug 2023"},
    {"settings": {"mpi_ranks": 2, "threads": 1}},                   # MPI ranks
    {"settings": {"mpi_ranks": 1, "threads": 2}},
], ids=["scenario-one-ulp", "template-text", "input-files", "engine", "version", "mpi-ranks",
        "threads"])
def test_the_key_changes_with_everything_that_decides_the_result(change):
    assert _key(**change) != _key()


def test_a_one_ulp_change_of_a_parameter_changes_the_canonical_scenario():
    case = get_case("elastic_impact")
    a = case.build(case.resolve({"radius_m": "0.01"}))
    b = case.build(case.resolve({"radius_m": repr(math.nextafter(0.01, 1.0))}))
    assert a.canonical_json() != b.canonical_json()
    engine = LammpsEngine()
    files_a, files_b = engine.render(a).files, engine.render(b).files
    assert (store.run_key(a.canonical_json(), files_a, "lammps", "v", {})
            != store.run_key(b.canonical_json(), files_b, "lammps", "v", {}))


def test_run_directories_are_named_readably_with_the_key():
    key = _key()
    name = store.run_dir_name("elastic_impact", "lammps", "geometry=sphere_wall,velocity_m_s=2.0",
                              key)
    assert name == f"elastic_impact-lammps-geometry=sphere_wall_velocity_m_s=2.0-{key[:12]}"
    assert "/" not in store.run_dir_name("c", "e", "a/b\n c", key)


def test_an_atomic_write_that_crashes_leaves_the_old_file_and_no_debris(tmp_path, monkeypatch):
    path = tmp_path / "run.json"
    store.atomic_write_json(path, {"done": False, "status": "running"})

    real_fsync = os.fsync

    def crash(fd):  # the new content is half on disk when the disk fills up
        raise OSError("disk full")

    monkeypatch.setattr(os, "fsync", crash)
    with pytest.raises(OSError):
        store.atomic_write_json(path, {"done": True, "status": "ok"})
    monkeypatch.setattr(os, "fsync", real_fsync)
    assert json.loads(path.read_text()) == {"done": False, "status": "running"}
    assert store.read_run(tmp_path) is None, "a run that never finished writing is not done"
    assert [p.name for p in tmp_path.iterdir()] == ["run.json"]


def test_a_non_finite_value_is_refused_rather_than_written_as_invalid_json(tmp_path):
    with pytest.raises(ValueError):
        store.atomic_write_json(tmp_path / "x.json", {"v": float("nan")})
    assert not (tmp_path / "x.json").exists()


@pytest.mark.parametrize("content", ['{"done": true, "status": "ok"', "", "[1, 2]",
                                     '{"done": "yes"}', '{"status": "ok"}'])
def test_only_a_complete_record_that_says_done_counts_as_done(tmp_path, content):
    (tmp_path / "run.json").write_text(content)
    assert store.read_run(tmp_path) is None


def _fake_run(out, name, *, done=True, status="ok", engine="lammps", obs=1.0):
    run_dir = out / "runs" / name
    record = {"case": "elastic_impact", "variant": "default", "engine": engine,
              "engine_version": "v", "status": status, "reason": "", "wall_s": 0.3,
              "started": 1.0, "ended": 1.3, "exit_code": 0, "mpi_ranks": 1,
              "params": {"radius_m": 0.01, "wall_youngs_modulus_Pa": "inf"},
              "observables": {"contact_time_s": obs}, "native_parameters": {"dt_s": 1e-6}}
    store.atomic_write_json(run_dir / "run.json", {"done": done, "status": status,
                                                   "key": name, "record": record,
                                                   "checks": [], "host": "h"})
    return run_dir


def test_the_results_index_loads_every_finished_run_of_several_directories(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    _fake_run(a, "r1", obs=1.0)
    _fake_run(a, "r2", engine="liggghts", obs=2.0)
    _fake_run(a, "r3", done=False, status="interrupted")
    _fake_run(b, "r4", status="unstable", obs=float("1e9"))
    (a / "attempts" / "old").mkdir(parents=True)
    (a / "attempts" / "old" / "run.json").write_text('{"done": true}')
    frame = store.results_index(a, b)
    assert isinstance(frame, pd.DataFrame)
    assert sorted(frame["key"]) == ["r1", "r2", "r4"]
    assert set(frame.columns) >= {"case", "engine", "status", "run_dir", "param.radius_m",
                                  "obs.contact_time_s", "native.dt_s", "wall_s", "started"}
    assert frame.set_index("key").loc["r2", "obs.contact_time_s"] == 2.0
    assert len(store.results_index(tmp_path)) == 3, "a folder of results directories"
    assert len(store.results_index(a, include_unfinished=True)) == 3
    assert store.results_index(tmp_path / "empty").empty


def test_the_lock_is_exclusive_between_processes(tmp_path):
    """A second process cannot claim a run directory while the first holds it."""
    import subprocess
    import sys
    import time

    run_dir = tmp_path / "runs" / "r"
    with store.claim(run_dir):
        code = ("import sys,time; from workbench import store; print('ready', flush=True);\n"
                "t=time.time()\n"
                "with store.claim(__import__('pathlib').Path(sys.argv[1])): pass\n"
                "print(time.time()-t)")
        child = subprocess.Popen([sys.executable, "-c", code, str(run_dir)],
                                 stdout=subprocess.PIPE, text=True)
        assert child.stdout.readline().strip() == "ready"  # it is about to claim
        time.sleep(1.0)
        assert child.poll() is None, "the child must wait for the lock"
    waited = float(child.communicate(timeout=30)[0])
    assert waited >= 0.9
    assert not os.path.exists(run_dir), "claiming creates no run directory"
    assert (tmp_path / ".locks" / "r.lock").exists()
