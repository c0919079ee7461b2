"""``workbench bench``: the JSON contract on a tiny run of every engine, the wall/start-up split,
the log timers, and bad input. No timing thresholds: throughput is measured by the benchmark."""

from __future__ import annotations

import json

import pytest

from workbench.engines import ENGINE_NAMES
from workbench.engines.logs import loop_and_output_time

FIELDS = {"engine", "n_particles", "steps", "startup_s", "wall_s", "particle_steps_per_s"}
N, STEPS = 27, 200


@pytest.fixture(scope="module")
def tiny(cli):
    args = ["bench", "--n-particles", str(N), "--steps", str(STEPS), "--json"]
    for name in ENGINE_NAMES:
        args += ["--engine", name]
    proc = cli(*args, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout)


@pytest.mark.engine
@pytest.mark.slow
def test_one_row_per_engine_with_the_contract_fields(tiny):
    assert [r["engine"] for r in tiny] == list(ENGINE_NAMES)
    for r in tiny:
        assert FIELDS <= set(r), r
        assert r["status"] == "ok", r
        assert (r["n_particles"], r["steps"]) == (N, STEPS)


@pytest.mark.engine
@pytest.mark.slow
@pytest.mark.parametrize("engine", ENGINE_NAMES)
def test_wall_and_startup_split_the_process_time(tiny, engine):
    r = next(row for row in tiny if row["engine"] == engine)
    assert r["wall_s"] > 0 and r["startup_s"] > 0
    assert r["wall_s"] + r["startup_s"] == pytest.approx(r["process_wall_s"], rel=1e-9)
    assert r["particle_steps_per_s"] == pytest.approx(N * STEPS / r["wall_s"], rel=1e-12)
    assert r["peak_rss_MiB"] is None or r["peak_rss_MiB"] > 0
    assert r["timer"]


@pytest.mark.engine
@pytest.mark.slow
def test_the_table_prints_every_engine(cli):
    proc = cli("bench", "--engine", "lammps", "--engine", "liggghts", "--n-particles", "8",
               "--steps", "50", timeout=300)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert any(line.startswith("lammps") and " ok" in line for line in lines)
    assert any(line.startswith("liggghts") and " ok" in line for line in lines)


@pytest.mark.parametrize("args, field", [
    (["--n-particles", "0"], "--n-particles"),
    (["--steps", "0"], "--steps"),
    (["--engine", "lammmps"], "--engine"),
])
def test_bad_input_exits_2_naming_the_option(cli, args, field):
    proc = cli("bench", *args, "--json", timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert field in proc.stderr and proc.stdout == ""


def test_loop_time_parsers_subtract_the_output_section():
    lammps = ("Loop time of 2.5 on 1 procs for 100 steps with 8 atoms\n\n"
              "Section |  min time  |  avg time  |  max time  |%varavg| %total\n"
              "Pair    | 2.0        | 2.0        | 2.0        |   0.0 | 80\n"
              "Output  | 0.1        | 0.25       | 0.3        |   0.0 | 10\n")
    assert loop_and_output_time(lammps) == (2.5, 0.25)
    liggghts = ("Loop time of 3.4234 on 1 procs for 25585 steps with 343 atoms, finish time X\n"
                "Pair  time (%) = 2.45848 (71.814)\nOutpt time (%) = 0.0909918 (2.65793)\n")
    assert loop_and_output_time(liggghts) == (3.4234, 0.0909918)
    assert loop_and_output_time("no timer here") == (None, 0.0)
