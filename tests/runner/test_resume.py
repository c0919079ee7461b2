"""Reruns reuse finished runs and redo the rest; --force redoes everything; two runs never share
a directory; Ctrl-C stops cleanly and kill -9 loses nothing."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.engine

CASE = ["elastic_impact", "--set", "geometry=sphere_wall"]


def _env():
    return {k: v for k, v in os.environ.items() if k != "WORKBENCH_CONFIG"}


def _workbench(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "workbench", *args], capture_output=True,
                          text=True, timeout=timeout, env=_env(), stdin=subprocess.DEVNULL)


def _start(*args):
    return subprocess.Popen([sys.executable, "-m", "workbench", *args], env=_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            stdin=subprocess.DEVNULL)


def _records(out: Path) -> dict[str, dict]:
    """Every run.json under OUT/runs, parsed (a corrupt one fails the test here)."""
    return {p.parent.name: json.loads(p.read_text())
            for p in sorted((out / "runs").glob("*/run.json"))}


def _wait_for(predicate, timeout=60.0, every=0.05):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if predicate():
            return True
        time.sleep(every)
    return False


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split()[2] != "Z"
    except OSError:
        return False


def _fake_engine_pids(marker: str) -> list[int]:
    """Engine processes (the fake, or the real lmp it became) whose environment carries
    ``marker`` (set only in the engine profile's env, never in the runner's)."""
    pids = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            cmd = (d / "cmdline").read_bytes()
            env = (d / "environ").read_bytes()
        except OSError:
            continue
        if cmd and marker.encode() in env:
            pids.append(int(d.name))
    return pids


def test_a_rerun_reuses_finished_runs_and_force_redoes_them(tmp_path):
    out = tmp_path / "out"
    args = ["run", *CASE, "--engine", "lammps", "--engine", "liggghts", "--out", str(out)]
    first = _workbench(*args)
    assert first.returncode == 0, first.stdout + first.stderr
    one = _records(out)
    assert len(one) == 2 and all(r["done"] and r["status"] == "ok" for r in one.values())
    for r in one.values():  # the run.json contract
        assert r["argv"] and r["exit_code"] == 0 and r["ended"] >= r["started"]
        assert r["versions"]["engine"] and r["host"] and r["key"]
    again = _workbench(*args)
    assert again.returncode == 0
    assert again.stdout.count("(reused)") == 2
    assert _records(out) == one, "reused runs are not rewritten"
    forced = _workbench(*args, "--force")
    assert forced.returncode == 0 and "(reused)" not in forced.stdout
    three = _records(out)
    assert set(three) == set(one), "same keys, same directories"
    assert all(three[k]["written"] > one[k]["written"] for k in one)
    assert len(list((out / "attempts").iterdir())) == 2, "forced runs keep the old evidence"


def test_the_same_run_asked_twice_runs_once_in_one_directory_and_others_never_share(tmp_path):
    out = tmp_path / "out"
    proc = _workbench("run", "elastic_impact", "elastic_impact", "--set", "geometry=sphere_wall",
                      "--sweep", "velocity_m_s=1.0,2.0", "--engine", "lammps", "--jobs", "2",
                      "--out", str(out))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert len(summary["runs"]) == 4  # as requested
    dirs = {r["run_dir"] for r in summary["runs"]}
    assert len(dirs) == 2 and len(_records(out)) == 2
    assert not (out / "attempts").exists()


def test_two_runners_on_the_same_directory_never_write_one_run_twice(tmp_path):
    out = tmp_path / "out"
    args = ["run", *CASE, "--sweep", "velocity_m_s=1.0,2.0,3.0", "--engine", "lammps",
            "--jobs", "2", "--out", str(out)]
    a, b = _start(*args), _start(*args)
    outs = [p.communicate(timeout=300) for p in (a, b)]
    assert a.returncode == 0 and b.returncode == 0, outs
    records = _records(out)
    assert len(records) == 3 and all(r["done"] and r["status"] == "ok" for r in records.values())
    assert not (out / "attempts").exists(), "no run was started twice"
    reused = sum(o[0].count("(reused)") for o in outs)
    ran = sum(o[0].count(": ok\n") for o in outs)
    assert ran == 3 and reused == 3, outs  # each run executed exactly once between the two


def _slow_config(fake, tmp_path, marker):
    return fake.write_fake_config(tmp_path / "slow.toml", mode="slow",
                                  extra_env={"FAKE_SLEEP": "3.0", "WB_TEST_MARKER": marker})


SWEEP = "velocity_m_s=1.0,2.0,3.0,4.0,5.0,6.0"
#: Ctrl-C must land while runs are still waiting: with ten, four or more are still unstarted
#: when the signal is sent after the first two finished, even on a loaded machine where the
#: poll sees the condition late (six were once all done by then).
LONG_SWEEP = "velocity_m_s=" + ",".join(f"{v:.1f}" for v in range(1, 11))


def test_ctrl_c_kills_the_engines_marks_running_runs_interrupted_and_the_rerun_resumes(
        fake, tmp_path):
    marker = f"ctrlc-{os.getpid()}-{time.time()}"
    cfg = _slow_config(fake, tmp_path, marker)
    out = tmp_path / "out"
    args = ["--config", str(cfg), "run", *CASE, "--sweep", LONG_SWEEP, "--engine", "lammps",
            "--jobs", "2", "--out", str(out)]
    proc = _start(*args)
    assert _wait_for(lambda: sum(r["done"] for r in _records(out).values()) >= 2
                     and len(_fake_engine_pids(marker)) >= 2 if (out / "runs").exists()
                     else False), "runs did not start"
    engines = _fake_engine_pids(marker)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 3, stdout + stderr
    assert "interrupted" in stderr and "Traceback" not in stderr
    assert _wait_for(lambda: not any(_alive(p) for p in engines), timeout=5), \
        "the engines outlived Ctrl-C"
    records = _records(out)
    statuses = sorted(r["status"] for r in records.values())
    assert statuses.count("interrupted") >= 1
    assert all(r["done"] is False for r in records.values() if r["status"] == "interrupted")
    finished = {k for k, r in records.items() if r["done"]}
    assert all(records[k]["status"] == "ok" for k in finished) and len(finished) >= 2
    assert len(records) < 10, "runs not yet started were not started"
    partial = json.loads((out / "summary.json").read_text())
    assert {r["status"] for r in partial["runs"]} <= {"ok", "interrupted"}

    rerun = _workbench(*args)
    assert rerun.returncode == 0, rerun.stdout + rerun.stderr
    after = _records(out)
    assert len(after) == 10 and all(r["done"] and r["status"] == "ok" for r in after.values())
    assert rerun.stdout.count("(reused)") == len(finished)
    assert all(after[k]["written"] == records[k]["written"] for k in finished)


def test_kill_9_of_the_runner_mid_suite_loses_no_run_duplicates_none_corrupts_none(
        fake, tmp_path):
    marker = f"kill9-{os.getpid()}-{time.time()}"
    cfg = _slow_config(fake, tmp_path, marker)
    out = tmp_path / "out"
    args = ["--config", str(cfg), "run", *CASE, "--sweep", SWEEP, "--engine", "lammps",
            "--jobs", "2", "--out", str(out)]
    proc = _start(*args)
    assert _wait_for(lambda: (out / "runs").exists()
                     and sum(r["done"] for r in _records(out).values()) >= 2
                     and len(_fake_engine_pids(marker)) >= 1), "runs did not start"
    engines = _fake_engine_pids(marker)
    proc.kill()  # SIGKILL: no handler, no cleanup
    proc.communicate(timeout=30)
    assert _wait_for(lambda: not any(_alive(p) for p in engines), timeout=5), \
        "engines run on as orphans after the runner died"
    killed = _records(out)  # every run.json parses: none corrupt
    started = {p.name for p in (out / "runs").iterdir()}
    finished = {k for k, r in killed.items() if r["done"]}
    unfinished = started - finished
    assert finished and unfinished, "the kill should land mid-suite"
    assert all(killed[k]["status"] == "running" for k in unfinished if k in killed)

    rerun = _workbench(*args)
    assert rerun.returncode == 0, rerun.stdout + rerun.stderr
    after = _records(out)
    summary = json.loads((out / "summary.json").read_text())
    assert len(after) == 6, "no run lost, none duplicated"
    assert len({r["run_dir"] for r in summary["runs"]}) == 6
    assert all(r["done"] and r["status"] == "ok" for r in after.values())
    assert all(after[k]["written"] == killed[k]["written"] for k in finished), \
        "finished runs are reused, not redone"
    assert rerun.stdout.count("(reused)") == len(finished)
    assert len(list((out / "attempts").iterdir())) == len(unfinished)
    leftovers = [p for p in (out / "runs").rglob("*.tmp")]
    assert not any(p.name.startswith(".run.json") and p.parent.name in finished
                   for p in leftovers)
