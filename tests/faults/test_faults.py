"""Every engine fault ends as a run with status error, timeout or unstable and its evidence, and
the rest of the suite completes.

One suite exercises all faults at once: a sweep of the sphere speed on a fake LAMMPS (each speed
mapped to a fault through FAKE_PLAN) next to the real LIGGGHTS on the same variants. The blow-up
is also checked on the real engines at a time step five times the critical one.
"""

from __future__ import annotations

import json
import os
import time

import pytest

pytestmark = pytest.mark.engine

FAULTS = {  # speed -> (fake mode, expected status, words the reason must contain)
    "1.0": ("ok", "ok", ""),
    "2.0": ("crash", "error", "exited with status -11"),
    "3.0": ("hang", "timeout", "no result after 6 s; process group killed"),
    "4.0": ("error", "error", "ERROR: fake engine failure"),
    "5.0": ("empty", "error", "missing or empty"),
    "6.0": ("garbage", "error", ""),
    "7.0": ("lost", "unstable", "lost"),
    "8.0": ("nan", "unstable", "non-finite"),
    "9.0": ("growth", "unstable", "energy growth"),
}
SPEEDS = ",".join(FAULTS)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie is dead for our purpose
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split()[2] != "Z"
    except OSError:
        return False


@pytest.fixture(scope="module")
def suite(tmp_path_factory, fake):
    import subprocess
    import sys

    tmp = tmp_path_factory.mktemp("faults")
    cfg = fake.write_fake_config(tmp / "fake.toml",
                                 plan={speed: mode for speed, (mode, _, _) in FAULTS.items()},
                                 plan_file=tmp / "plan.json")
    out = tmp / "out"
    env = {k: v for k, v in os.environ.items() if k != "WORKBENCH_CONFIG"}
    started = time.time()
    proc = subprocess.run(
        [sys.executable, "-m", "workbench", "--config", str(cfg), "run", "elastic_impact",
         "--sweep", f"velocity_m_s={SPEEDS}", "--engine", "lammps", "--engine", "liggghts",
         "--jobs", "2", "--timeout", "6", "--out", str(out)],
        capture_output=True, text=True, timeout=300, env=env, stdin=subprocess.DEVNULL)
    return {"proc": proc, "out": out, "runs": fake.summary_runs(out), "config": cfg,
            "plan": tmp / "plan.json", "wall_s": time.time() - started}


def _lammps_run(suite, speed: str) -> dict:
    return suite["runs"][("elastic_impact", f"velocity_m_s={speed}", "lammps")]


def test_a_suite_with_faulty_runs_completes_and_exits_3(suite):
    proc = suite["proc"]
    assert proc.returncode == 3, proc.stderr[-2000:]
    assert len(suite["runs"]) == 2 * len(FAULTS)
    assert "Traceback" not in proc.stderr


def test_the_healthy_engine_finishes_every_run_of_the_faulty_suite(suite):
    for speed in FAULTS:
        run = suite["runs"][("elastic_impact", f"velocity_m_s={speed}", "liggghts")]
        assert run["status"] == "ok", run["reason"]
        assert run["observables"]["contact_time_s"] > 0


@pytest.mark.parametrize("speed", list(FAULTS))
def test_each_fault_gets_its_status_and_evidence(suite, speed):
    mode, status, words = FAULTS[speed]
    run = _lammps_run(suite, speed)
    assert run["status"] == status, (mode, run["reason"])
    assert words.lower() in run["reason"].lower(), (mode, run["reason"])
    run_dir = run["run_dir"]
    stored = json.loads(open(os.path.join(run_dir, "run.json")).read())
    assert stored["done"] is True and stored["status"] == status
    assert os.path.exists(os.path.join(run_dir, "stdout.txt"))
    if status != "ok":
        assert run["reason"], "a failed run says why"
        assert stored["record"]["argv"], "the evidence names the command"
        assert stored["record"]["evidence"] or mode in ("empty",), "the output tail is kept"
        verdicts = {c["verdict"] for c in stored["checks"]}
        assert verdicts == {"error"}, "a failed run's observables are errors, not passes"


def test_a_hung_engine_is_killed_with_its_whole_process_group(suite):
    run = _lammps_run(suite, "3.0")
    assert run["status"] == "timeout"
    assert 5.5 < run["wall_s"] < 30
    pids = [int(p) for p in open(os.path.join(run["run_dir"], "fake_pids.txt")).read().split()]
    assert len(pids) == 2
    deadline = time.time() + 5
    while any(_pid_alive(p) for p in pids) and time.time() < deadline:
        time.sleep(0.1)
    assert not any(_pid_alive(p) for p in pids), "engine or its child survived the timeout"


def test_a_crash_records_the_signal_exit_status(suite):
    run = _lammps_run(suite, "2.0")
    assert run["exit_code"] == -11


def test_a_rerun_redoes_only_the_failed_runs(suite, fake, tmp_path):
    """Reuse: the 9 LIGGGHTS runs and the ok/unstable fake runs are not redone; the failed
    ones are, their first attempt set aside as evidence."""
    import subprocess
    import sys

    out = suite["out"]
    before = {p.parent.name: json.loads(p.read_text())["written"] for p in fake.run_files(out)}
    suite["plan"].write_text("{}")  # the engine "got fixed"; its configuration is the same
    cfg = suite["config"]
    env = {k: v for k, v in os.environ.items() if k != "WORKBENCH_CONFIG"}
    proc = subprocess.run(
        [sys.executable, "-m", "workbench", "--config", str(cfg), "run", "elastic_impact",
         "--sweep", f"velocity_m_s={SPEEDS}", "--engine", "lammps", "--engine", "liggghts",
         "--jobs", "2", "--timeout", "6", "--out", str(out)],
        capture_output=True, text=True, timeout=300, env=env, stdin=subprocess.DEVNULL)
    after = {p.parent.name: json.loads(p.read_text()) for p in fake.run_files(out)}
    assert set(after) == set(before), "same run directories: none lost, none added"
    redone = {name for name in after if after[name]["written"] != before[name]}
    failed = {_lammps_run(suite, s)["run_dir"].rsplit("/", 1)[1]
              for s, (_, status, _) in FAULTS.items() if status in ("error", "timeout")}
    assert redone == failed
    assert all(after[n]["status"] == "ok" for n in failed)
    attempts = sorted(p.name for p in (out / "attempts").iterdir())
    assert len(attempts) == len(failed)
    assert proc.stdout.count("(reused)") == 2 * len(FAULTS) - len(failed)
    # unstable runs were reused, so the suite still exits 3 (unexpected instability)
    assert proc.returncode == 3


def test_a_real_engine_at_five_times_the_critical_step_blows_up_detectably(cli, tmp_path):
    from workbench.engines.liggghts import LiggghtsEngine

    if not LiggghtsEngine().available():
        pytest.skip("liggghts is not installed (apt-get install --no-install-recommends liggghts)")
    out = tmp_path / "out"
    proc = cli("run", "elastic_impact", "--set", "geometry=sphere_wall", "--set", "dt_s=1e-4",
               "--set", "force_dt=true", "--engine", "lammps", "--engine", "liggghts",
               "--out", str(out))
    # the variant expects the instability (dt above dt_crit with force_dt): its check passes
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    data = json.loads((out / "summary.json").read_text())
    assert {r["engine"]: r["status"] for r in data["runs"]} == {"lammps": "unstable",
                                                                "liggghts": "unstable"}
    for r in data["runs"]:
        assert "energy growth" in r["reason"] or "lost" in r["reason"].lower()
    stability = [c for c in data["checks"] if c["observable"] == "stability"]
    assert len(stability) == 2 and {c["verdict"] for c in stability} == {"pass"}
