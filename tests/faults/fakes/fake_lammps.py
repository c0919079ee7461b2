#!/usr/bin/env python3
"""A fake LAMMPS for the fault tests: it answers the version probe like the real one (it execs
the real ``lmp`` for ``-h``) and, for a run, misbehaves as told by its environment (set in the
workbench profile's ``env``):

* ``FAKE_MODE`` — one mode for every run, or
* ``FAKE_PLAN`` — a JSON object from the first sphere's speed (``repr`` of ``|v|`` in
  scenario.json) to a mode, so one suite can exercise every fault at once, or
* ``FAKE_PLAN_FILE`` — the path of a file holding that JSON object (a test can "fix the engine"
  by rewriting the file, without changing the configuration, which is part of the run key).

Modes: ``ok`` (run the real engine), ``crash`` (SIGSEGV), ``hang`` (never returns; a child
process hangs too, both pids written to ``fake_pids.txt``), ``error`` (real run, then an ERROR
line, exit 0), ``empty`` (exit 0, no output), ``garbage`` (exit 0, the dump overwritten by
garbage), ``lost`` (atom 2 disappears from the second half of the dump), ``nan`` (a velocity
becomes NaN), ``growth`` (velocities grow a thousandfold in the second half), ``slow`` (sleep
``FAKE_SLEEP`` seconds, then run the real engine), ``killparent`` (kill the process that started
the engine with SIGKILL: a SLURM job that dies without a result).
``FAKE_REAL`` is the real ``lmp``.
"""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

REAL = os.environ["FAKE_REAL"]
DUMP = Path("particles.dump")


def mode() -> str:
    plan = os.environ.get("FAKE_PLAN")
    if os.environ.get("FAKE_PLAN_FILE"):
        plan = Path(os.environ["FAKE_PLAN_FILE"]).read_text()
    if plan:
        spheres = json.loads(Path("scenario.json").read_text())["spheres"]
        speed = math.sqrt(sum(c * c for c in spheres[0]["velocity_m_s"]))
        return json.loads(plan).get(repr(speed), "ok")
    return os.environ.get("FAKE_MODE", "ok")


def run_real() -> int:
    return subprocess.call([REAL, *sys.argv[1:]], stdin=subprocess.DEVNULL)


def frames(text: str) -> list[list[str]]:
    """The dump as a list of frames, each its list of lines (from ITEM: TIMESTEP)."""
    out: list[list[str]] = []
    for line in text.split("\n"):
        if line.startswith("ITEM: TIMESTEP"):
            out.append([])
        if out:
            out[-1].append(line)
    return out


def rewrite(edit) -> None:
    fr = frames(DUMP.read_text())
    half = len(fr) // 2
    for k, frame in enumerate(fr):
        if k >= half:
            edit(frame)
    DUMP.write_text("\n".join("\n".join(f) for f in fr) + "\n")


def drop_atom_2(frame: list[str]) -> None:
    rows = [r for r in frame[9:] if r.strip() and r.split()[0] != "2"]
    frame[3] = str(len(rows))
    frame[9:] = rows


def scale_velocity(factor: float):
    def edit(frame: list[str]) -> None:
        header = frame[8].split()[2:]
        cols = [header.index(c) for c in ("vx", "vy", "vz")]
        for i in range(9, len(frame)):
            parts = frame[i].split()
            if parts:
                for c in cols:
                    parts[c] = repr(float(parts[c]) * factor) if factor == factor else "nan"
                frame[i] = " ".join(parts)
    return edit


def main() -> int:
    if "-h" in sys.argv[1:]:
        os.execv(REAL, [REAL, *sys.argv[1:]])
    m = mode()
    if m == "ok":
        os.execv(REAL, [REAL, *sys.argv[1:]])
    if m == "crash":
        print("fake: about to crash", flush=True)
        os.kill(os.getpid(), signal.SIGSEGV)
    if m == "hang":
        child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(3600)"])
        Path("fake_pids.txt").write_text(f"{os.getpid()} {child.pid}\n")
        print("fake: hanging", flush=True)
        time.sleep(3600)
    if m == "killparent":
        print("fake: killing the process that started me", flush=True)
        os.kill(os.getppid(), signal.SIGKILL)
        time.sleep(5)
        return 0
    if m == "slow":
        time.sleep(float(os.environ.get("FAKE_SLEEP", "1")))
        os.execv(REAL, [REAL, *sys.argv[1:]])
    if m == "empty":
        return 0
    rc = run_real()
    if m == "error":
        print("ERROR: fake engine failure (exit status 0 anyway)", flush=True)
        return 0
    if m == "garbage":
        DUMP.write_text("\x00\x17 this is not a dump \ufffd\n" * 20)
        return 0
    if m == "lost":
        rewrite(drop_atom_2)
    elif m == "nan":
        rewrite(scale_velocity(float("nan")))
    elif m == "growth":
        rewrite(scale_velocity(1e3))
    return rc


if __name__ == "__main__":
    sys.exit(main())
