"""The SLURM executor against a real single-node SLURM cluster (Debian's slurm-wlm with munge),
started by the fixture on loopback in a temporary directory and stopped in teardown. The run
store is the shared filesystem (here: the same disk)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = [pytest.mark.engine, pytest.mark.slow]

CTLD_PORT, SLURMD_PORT = 16817, 16818


def _free(port: int) -> bool:
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def _read_pid(path: Path) -> int | None:
    try:
        return int(path.read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return None


@pytest.fixture(scope="module")
def slurm_cluster(tmp_path_factory):
    needed = ["munged", "slurmctld", "slurmd", "sbatch", "squeue", "sinfo", "scancel"]
    missing = [c for c in needed if shutil.which(c) is None]
    if missing:
        pytest.skip(f"SLURM not installed ({', '.join(missing)} missing): "
                    "apt-get install --no-install-recommends slurm-wlm munge")
    if os.geteuid() != 0:
        pytest.skip("the single-node SLURM fixture runs its daemons as root")
    if not (_free(CTLD_PORT) and _free(SLURMD_PORT)):
        pytest.skip(f"ports {CTLD_PORT}/{SLURMD_PORT} are in use (another SLURM running?)")
    d = tmp_path_factory.mktemp("slurm")
    host = socket.gethostname().split(".")[0]
    key = d / "munge.key"
    key.write_bytes(os.urandom(1024))
    key.chmod(0o400)
    sock = d / "munge.socket"
    subprocess.run(["munged", "--force", f"--key-file={key}", f"--socket={sock}",
                    f"--pid-file={d / 'munged.pid'}", f"--log-file={d / 'munged.log'}",
                    f"--seed-file={d / 'munged.seed'}"], check=True, timeout=30)
    (d / "state").mkdir()
    (d / "spool").mkdir()
    conf = d / "slurm.conf"
    conf.write_text(f"""ClusterName=workbench-test
SlurmctldHost={host}(127.0.0.1)
SlurmctldPort={CTLD_PORT}
SlurmdPort={SLURMD_PORT}
AuthType=auth/munge
CryptoType=crypto/munge
AuthInfo=socket={sock}
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SwitchType=switch/none
SlurmUser=root
SlurmdUser=root
StateSaveLocation={d / 'state'}
SlurmdSpoolDir={d / 'spool'}
SlurmctldPidFile={d / 'slurmctld.pid'}
SlurmdPidFile={d / 'slurmd.pid'}
SlurmctldLogFile={d / 'slurmctld.log'}
SlurmdLogFile={d / 'slurmd.log'}
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
ReturnToService=2
MinJobAge=2
NodeName={host} NodeAddr=127.0.0.1 CPUs=2 RealMemory=4000 State=UNKNOWN
PartitionName=debug Nodes={host} Default=YES MaxTime=INFINITE State=UP
""")
    env = dict(os.environ, SLURM_CONF=str(conf))
    try:
        subprocess.run(["slurmctld", "-f", str(conf)], env=env, check=True, timeout=30)
        subprocess.run(["slurmd", "-f", str(conf)], env=env, check=True, timeout=30)
        deadline = time.time() + 30
        while time.time() < deadline:
            out = subprocess.run(["sinfo", "-h", "-o", "%T"], env=env, capture_output=True,
                                 text=True, timeout=10)
            if out.returncode == 0 and out.stdout.strip() in ("idle", "mixed"):
                break
            time.sleep(0.5)
        else:
            logs = "\n".join((d / n).read_text(errors="replace")[-1500:]
                             for n in ("slurmctld.log", "slurmd.log") if (d / n).exists())
            pytest.fail(f"the SLURM node did not become idle within 30 s:\n{logs}")
        yield {"conf": conf, "env": env, "dir": d}
    finally:
        for name in ("slurmd.pid", "slurmctld.pid", "munged.pid"):
            pid = _read_pid(d / name)
            if pid:
                try:
                    os.kill(pid, signal.SIGTERM)
                except ProcessLookupError:
                    continue
                for _ in range(50):
                    try:
                        os.kill(pid, 0)
                    except ProcessLookupError:
                        break
                    time.sleep(0.1)
                else:
                    os.kill(pid, signal.SIGKILL)


def _workbench(env, *args, timeout=300):
    env = {k: v for k, v in env.items() if k != "WORKBENCH_CONFIG"}
    return subprocess.run([sys.executable, "-m", "workbench", *args], capture_output=True,
                          text=True, timeout=timeout, env=env, stdin=subprocess.DEVNULL)


def test_runs_on_slurm_give_the_local_results_in_the_same_store_layout(slurm_cluster, tmp_path):
    env = slurm_cluster["env"]
    args = ["run", "elastic_impact", "--set", "geometry=sphere_wall", "--engine", "lammps",
            "--engine", "liggghts"]
    slurm_out, local_out = tmp_path / "slurm", tmp_path / "local"
    proc = _workbench(env, *args, "--executor", "slurm", "--slurm-partition", "debug",
                      "--slurm-time-min", "5", "--slurm-cpus-per-task", "1",
                      "--out", str(slurm_out))
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert "slurm: submitted job array" in proc.stdout
    local = _workbench(env, *args, "--out", str(local_out))
    assert local.returncode == 0
    s = {r["engine"]: r for r in json.loads((slurm_out / "summary.json").read_text())["runs"]}
    lo = {r["engine"]: r for r in json.loads((local_out / "summary.json").read_text())["runs"]}
    assert set(s) == {"lammps", "liggghts"}
    for engine in s:
        assert s[engine]["status"] == "ok"
        assert s[engine]["observables"] == lo[engine]["observables"]
        # same key, same directory name: the store does not care where a run executed
        assert Path(s[engine]["run_dir"]).name == Path(lo[engine]["run_dir"]).name
        stored = json.loads(Path(s[engine]["run_dir"], "run.json").read_text())
        assert stored["done"] and stored["record"]["pid"] != os.getpid()
    assert list((slurm_out / "slurm").iterdir()), "submitit's job folders are kept as evidence"
    again = _workbench(env, *args, "--executor", "slurm", "--out", str(slurm_out))
    assert again.returncode == 0 and again.stdout.count("(reused)") == 2
    assert "submitted" not in again.stdout, "nothing to submit when every run is done"


def test_a_slurm_job_that_dies_without_a_result_is_an_error_and_the_rest_completes(
        slurm_cluster, fake, tmp_path):
    env = slurm_cluster["env"]
    cfg = fake.write_fake_config(tmp_path / "fake.toml", plan={"2.0": "killparent"})
    out = tmp_path / "out"
    proc = _workbench(env, "--config", str(cfg), "run", "elastic_impact", "--set",
                      "geometry=sphere_wall", "--sweep", "velocity_m_s=1.0,2.0", "--engine",
                      "lammps", "--executor", "slurm", "--slurm-time-min", "5", "--out", str(out))
    assert proc.returncode == 3, proc.stdout[-3000:] + proc.stderr[-3000:]
    runs = {r["variant"]: r for r in json.loads((out / "summary.json").read_text())["runs"]}
    assert runs["geometry=sphere_wall,velocity_m_s=1.0"]["status"] == "ok"
    dead = runs["geometry=sphere_wall,velocity_m_s=2.0"]
    assert dead["status"] == "error"
    assert "without a result" in dead["reason"] and "SLURM job" in dead["reason"]
    stored = json.loads(Path(dead["run_dir"], "run.json").read_text())
    assert stored["done"] is True and stored["status"] == "error"
    assert stored["record"]["evidence"], "the job's log tail is kept"
