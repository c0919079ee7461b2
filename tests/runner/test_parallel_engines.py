"""Real engines in parallel and under MPI: concurrent YADE instances do not collide (ports,
files), and one scenario on 2 MPI ranks gives the 1-rank result on LIGGGHTS and LAMMPS."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.engine


def _workbench(*args, timeout=300):
    env = {k: v for k, v in os.environ.items() if k != "WORKBENCH_CONFIG"}
    return subprocess.run([sys.executable, "-m", "workbench", *args], capture_output=True,
                          text=True, timeout=timeout, env=env, stdin=subprocess.DEVNULL)


def _summary(out: Path) -> dict:
    return json.loads((out / "summary.json").read_text())


def test_concurrent_yade_runs_do_not_collide(tmp_path):
    from workbench.engines.yade import YadeEngine

    if not YadeEngine().available():
        pytest.skip("yade is not installed (apt-get install --no-install-recommends yade)")
    out = tmp_path / "out"
    proc = _workbench("run", "elastic_impact", "--set", "geometry=sphere_wall", "--sweep",
                      "velocity_m_s=1.0,2.0,4.0", "--engine", "yade", "--jobs", "3",
                      "--out", str(out))
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    runs = _summary(out)["runs"]
    assert [r["status"] for r in runs] == ["ok"] * 3
    records = [json.loads(Path(r["run_dir"], "run.json").read_text())["record"] for r in runs]
    # they really ran at the same time
    assert max(r["started"] for r in records) < min(r["ended"] for r in records)
    # and each got its own physics: Hertz contact time falls as v^(-1/5)
    t = [r["observables"]["contact_time_s"] for r in runs]
    assert t[0] > t[1] > t[2]
    assert t[0] / t[2] == pytest.approx(4.0 ** 0.2, rel=0.02)
    assert len({r["run_dir"] for r in runs}) == 3


@pytest.mark.parametrize("engine", ["lammps", "liggghts"])
def test_two_mpi_ranks_give_the_one_rank_result(engine, tmp_path):
    from workbench.engines import get_engine

    if not get_engine(engine).available():
        pytest.skip(f"{engine} is not installed")
    out = tmp_path / "out"
    args = ["run", "elastic_impact", "--engine", engine, "--out", str(out)]  # sphere_sphere
    one = _workbench(*args)
    two = _workbench(*args, "--mpi-ranks", "2")
    assert one.returncode == 0, one.stdout[-2000:] + one.stderr[-2000:]
    assert two.returncode == 0, two.stdout[-2000:] + two.stderr[-2000:]
    assert "2 MPI ranks" in two.stdout and "(reused)" not in two.stdout
    runs = [json.loads(p.read_text()) for p in sorted((out / "runs").glob("*/run.json"))]
    by_ranks = {r["record"]["mpi_ranks"]: r for r in runs}
    assert set(by_ranks) == {1, 2}, "the ranks are part of the run identity"
    assert by_ranks[1]["key"] != by_ranks[2]["key"]
    argv2 = by_ranks[2]["record"]["argv"]
    assert "-np" in argv2 or "-n" in argv2
    log = Path(by_ranks[2]["record"]["run_dir"], f"log.{engine}").read_text()
    assert "on 2 procs" in log and "MPI processor grid" in log
    o1, o2 = by_ranks[1]["record"]["observables"], by_ranks[2]["record"]["observables"]
    assert set(o1) == set(o2) and o1
    for name in o1:
        assert o2[name] == pytest.approx(o1[name], rel=1e-9, abs=1e-15), name
    figures = {n: abs(o2[n] - o1[n]) / abs(o1[n]) if o1[n] else abs(o2[n]) for n in o1}
    print(f"MPI {engine} 2 vs 1 ranks, relative differences: {figures}")
